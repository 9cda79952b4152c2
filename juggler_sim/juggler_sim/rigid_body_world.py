"""A second hardware world, without MuJoCo: the arm's rigid-body dynamics, ball flight, impacts.

What :class:`juggler_sim.world.SimWorld` does with a MuJoCo model, this does from the arm's own
parameter file and the project's shared models only (no ROS):

* **Arm**: eq. (1) of Nakashima et al., M(q) qdd + C(q, qd) qd + N(q) + D qd = tau, the one
  rigid-body model of the project (``juggler_description.chain_dynamics.ChainDynamics``) of the
  chain the datasheet describes (``buehgler_chain`` / ``load_wall_arm``: the parameter file the
  controller reads, or another one, ``arm_parameters``). Integrated by semi-implicit Euler
  (velocity first, then position with the new velocity) at the physics step, the torque held over
  the control period and clipped at the datasheet's ``torque_max``, as MuJoCo's Euler integrator
  does; the acceleration qdd is evaluated once per ``step`` call (one control period: the
  torque is constant over it, and M(q), C, N barely change in 2 ms), which halves the cost
  of a numpy world that must keep up with the wall clock in real time. It is the same model's
  plain-float path (``juggler_description.float_chain``: M(q) by composite rigid bodies, the
  bias by the float RNEA, both on one forward-kinematics pass, a Cholesky solve; pinned to
  ``ChainDynamics`` and to MuJoCo by tests), a few times cheaper than numpy on 3-vectors. No joint
  range stops and no friction beyond the datasheet's viscous ``damping``.
* **Balls**: eq. (2)'s exact flight (``juggler_interfaces.ballistics.predict_ball``) between
  impacts; no drag, no spin, balls do not meet each other or the arm's links.
* **Impacts**: eq. (3) (``ballistics.impact_velocity``) with the striking face of
  ``juggler_description.striker_surface`` (the paddle of eq. (5), the racket) and the robot's
  fixed surfaces (the wall), and the floor plane. In each physics step a ball whose centre was in
  front of a face at the step's start, is within a ball radius of it at the end, moving into it,
  and projects onto the face, touches it at the time the signed distance crosses the radius
  (linear in the step, the face's pose interpolated in joint space); eq. (3) gives the jump
  with the face's material-point velocity there (``serial_chain.geometric_jacobian``). The
  contact lasts to the step's end, as MuJoCo's does (a real ball's ~1 ms): the ball flies on
  into the face and its velocity turns there, the turn uniform over a physics step after the
  touch, as the observer's ``contact_duration`` models it. A ball slower than ``REST_SPEED``
  into the floor comes to rest on it (no stream of ever smaller bounces). A ball the striker
  cannot reach within a ``step`` call (a bound from the chain's tool origin, ``_StrikerReach``)
  skips the striker's kinematics altogether.
* **Exposures**: ``on_step`` (if set) is called after every physics step with the world time,
  so a camera can take the balls' state at its own exposure instants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from juggler_description.buehgler_kinematics import buehgler_chain, load_arm_datasheet
from juggler_description.chain_dynamics import ChainDynamics
from juggler_description.float_chain import float_chain
from juggler_description.serial_chain import SerialChain, geometric_jacobian
from juggler_description.striker_surface import Surface, striker_model, wall
from juggler_description.wall_arm_kinematics import load_wall_arm
from juggler_interfaces.ballistics import GRAVITY, impact_velocity, predict_ball
from juggler_sim.robots import RobotDescription, floor_height, get_robot
from juggler_sim.world_state import BallStates, ImpactEvent, JointState

Array = np.ndarray

#: m/s: a ball meeting the floor slower than this along the normal comes to rest there
REST_SPEED = 0.05
BALL_RADIUS = 0.02


@dataclass(frozen=True)
class ArmParameters:
    """What the integrator takes from an arm's parameter file."""

    chain: SerialChain
    damping: Array
    torque_max: Array


def load_arm_parameters(robot: str, path: str = '') -> ArmParameters:
    """The chain, damping and torque limits of ``robot``'s datasheet (``''``: the packaged one)."""
    if robot == 'buehgler':
        ds = load_arm_datasheet(path or None)
        return ArmParameters(buehgler_chain(ds), np.array(ds.joints.damping),
                             np.array(ds.joints.torque_max))
    if robot == 'wall_arm':
        arm = load_wall_arm(path or None)
        return ArmParameters(arm.chain, arm.damping, arm.torque_max)
    raise ValueError(f"unknown robot {robot!r}: expected 'buehgler' or 'wall_arm'")


@dataclass
class _Face:
    """A surface balls bounce off: ``surface(q)``, its restitution and its impact category."""

    body: str
    restitution: float
    surface: Callable[[Array], Surface]
    moving: bool


class RigidBodyWorld:
    """Arm and balls of ``robot``, stepped at ``timestep``; the interface of ``SimWorld``."""

    def __init__(self, robot: str | RobotDescription = 'buehgler', n_balls: int = 1,
                 alpha: float = 0.8, timestep: float = 1e-3, arm_parameters: str = '',
                 floor_restitution: float = 0.7, wall_restitution: float = 0.91) -> None:
        self.robot = get_robot(robot)
        self.joint_names = self.robot.joint_names
        params = load_arm_parameters(self.robot.name, arm_parameters)
        if tuple(params.chain.joints[i].name for i in params.chain.active) != self.joint_names:
            raise ValueError(f'{arm_parameters or "the datasheet"}: joints '
                             f'{[j.name for j in params.chain.joints]}, expected the actuated '
                             f'{list(self.joint_names)}')
        self.chain = params.chain
        self.dynamics = ChainDynamics(params.chain, params.damping, GRAVITY)
        self._float_chain = float_chain(params.chain)   # the same model in plain floats
        self._damping = params.damping.tolist()
        self.torque_max = params.torque_max
        self._torque_max = params.torque_max.tolist()
        self.timestep = float(timestep)
        self.n_balls = int(n_balls)
        self.radius = BALL_RADIUS
        striker = striker_model(self.robot.name)
        floor_z = floor_height(self.robot)
        floor = Surface('floor', np.array([0.0, 0.0, floor_z]), np.array([0.0, 0.0, 1.0]),
                        np.eye(3)[:, :2], (np.inf, np.inf))
        self.faces = [_Face(self.robot.striker_geom, float(alpha), striker.surface, True),
                      _Face('floor', float(floor_restitution), lambda q: floor, False)]
        if self.robot.wall_geom is not None:
            the_wall = wall()
            self.faces.append(_Face('wall', float(wall_restitution), lambda q: the_wall, False))
        self.on_step: Callable[[float], None] | None = None
        self._surface_cache: list[tuple[bytes, list[_Plane]]] = [(b'', [])]
        self._fixed = [_Plane.of(face.surface(self.robot.home_q)) for face in self.faces]
        self._reach = _StrikerReach(self.chain, striker.surface)
        self.steps = 0
        self.q = np.asarray(self.robot.home_q, float).copy()
        self.qd = np.zeros_like(self.q)
        self.tau = np.zeros_like(self.q)
        self.balls = np.zeros((self.n_balls, 6))
        self.active = np.zeros(self.n_balls, bool)
        self.resting = np.zeros(self.n_balls, bool)

    @property
    def time(self) -> float:
        return self.steps * self.timestep

    # --- arm ----------------------------------------------------------------------------
    def set_arm_state(self, q: Array, qd: Array | None = None) -> None:
        self.q = np.asarray(q, float).copy()
        self.qd = np.zeros_like(self.q) if qd is None else np.asarray(qd, float).copy()

    def joint_state(self) -> JointState:
        return JointState(self.joint_names, self.q.copy(), self.qd.copy(), self.tau.copy())

    def clamp_torques(self, torques: Array) -> Array:
        tau = np.asarray(torques, float).reshape(-1).tolist()   # floats: numpy's calls cost more
        if len(tau) != len(self.joint_names) or not all(map(math.isfinite, tau)):
            raise ValueError(f'expected {len(self.joint_names)} finite torques, got {torques!r}')
        return np.array([min(max(t, -m), m) for t, m in zip(tau, self._torque_max)])

    def step(self, torques: Array, n_steps: int = 1) -> list[ImpactEvent]:
        """Apply ``torques`` for ``n_steps`` physics steps; the impacts in them, in time order."""
        self.tau = self.clamp_torques(torques)
        h = self.timestep
        events: list[ImpactEvent] = []
        qdd = np.array(self._float_chain.forward_dynamics(self.q, self.qd, self.tau, GRAVITY,
                                                          self._damping))
        # the balls the striker cannot reach in these steps skip its face (no kinematics)
        near = self._reach.near(self._float_chain.frames(self.q).tool_origin, self.qd, qdd,
                                n_steps * h, self.balls, self.radius)
        for _ in range(n_steps):
            q0, qd0 = self.q, self.qd
            self.qd = qd0 + h * qdd
            self.q = q0 + h * self.qd
            t0 = self.time
            self.steps += 1
            for i in range(self.n_balls):
                if not self.active[i] or self.resting[i]:
                    continue
                if near[i]:
                    before, after = self._surfaces(q0), self._surfaces(self.q)
                else:
                    before = after = self._fixed
                events += self._fly(i, t0, q0, self.q, before, after, near[i])
            if self.on_step is not None:
                self.on_step(self.time)
        return events

    # --- balls --------------------------------------------------------------------------
    def _check_ball(self, ball_id: int) -> None:
        if not 0 <= ball_id < self.n_balls:
            raise ValueError(f'no ball {ball_id}: the world has {self.n_balls}')

    def spawn_ball(self, ball_id: int, position: Array, velocity: Array = (0.0, 0.0, 0.0)
                   ) -> None:
        self._check_ball(ball_id)
        self.balls[ball_id] = np.concatenate([np.asarray(position, float),
                                              np.asarray(velocity, float)])
        self.active[ball_id], self.resting[ball_id] = True, False

    def park_ball(self, ball_id: int) -> None:
        self._check_ball(ball_id)
        self.active[ball_id], self.resting[ball_id] = False, False
        self.balls[ball_id] = 0.0

    def perturb_ball(self, ball_id: int, delta_v: Array) -> None:
        self._check_ball(ball_id)
        if not self.active[ball_id]:
            raise ValueError(f'ball {ball_id} is parked')
        self.balls[ball_id, 3:] += np.asarray(delta_v, float)
        self.resting[ball_id] = False

    def ball_states(self) -> BallStates:
        return BallStates(self.balls[:, :3].copy(), self.balls[:, 3:].copy(), self.active.copy())

    # --- flight and impacts -------------------------------------------------------------
    def _surfaces(self, q: Array) -> list[_Plane]:
        """Each face at joint positions q (the last two q's kept: a step's end is the next
        one's start)."""
        key = q.tobytes()
        for k, faces in self._surface_cache:
            if k == key:
                return faces
        faces = [_Plane.of(face.surface(q)) if face.moving else fixed
                 for face, fixed in zip(self.faces, self._fixed)]
        self._surface_cache = [self._surface_cache[-1], (key, faces)]
        return faces

    def _fly(self, i: int, t0: float, q0: Array, q1: Array, before: list[_Plane],
             after: list[_Plane], moving: bool) -> list[ImpactEvent]:
        """Ball ``i`` through the step from t0 (arm q0 -> q1, the faces ``before`` and
        ``after``; the moving ones only if ``moving``): flight, at most one impact."""
        h, w0 = self.timestep, self.balls[i]
        w1 = predict_ball(w0, h)
        b0, b1 = w0[:3].tolist(), w1[:3].tolist()
        for face, p0, p1 in zip(self.faces, before, after):
            if face.moving and not moving:
                continue
            d0 = p0.distance(b0)
            d1 = p1.distance(b1) - self.radius
            if d0 <= 0.0 or d1 > 0.0:   # centre behind the face at the start, or not touching
                continue
            # the touch: signed distance to the radius crosses zero, linear over the step
            frac = float(np.clip((d0 - self.radius) / (d0 - self.radius - d1), 0.0, 1.0))
            q = q0 + frac * (q1 - q0)
            s = face.surface(q)
            w = predict_ball(w0, frac * h)
            point = w[:3] - self.radius * s.normal
            v = (geometric_jacobian(self.chain, q, point)[:3] @ self.qd if face.moving
                 else np.zeros(3))
            if not s.contains(w[:3]) or float(s.normal @ (w[3:] - v)) >= 0.0:
                continue   # beside the face, or already separating
            # The contact lasts to the step's end: the ball flies on into the face and its
            # velocity turns there by eq. (3)'s jump at the touch (the face's velocity there).
            # MuJoCo's contact takes one physics step, a real ball's ~1 ms; the observer models
            # the turn uniform over contact_duration after the touch. A turn at the touch itself
            # put its anchor ~3 mm off (closing speed x contact_duration / 2): 70-110 cm/s
            # errors one frame after (issue 12, docs/results.md).
            after_v = impact_velocity(w[3:], v, s.normal, face.restitution)
            event = ImpactEvent(i, t0 + frac * h, t0 + h, face.body, face.body, -1,
                                point, s.normal.copy(), w[3:].copy(), after_v, v, v)
            if not face.moving and float(s.normal @ after_v) < REST_SPEED:
                self.balls[i] = np.concatenate([w[:3], np.zeros(3)])
                self.resting[i] = True
                return [event]
            self.balls[i] = np.concatenate([w1[:3], w1[3:] + (after_v - w[3:])])
            return [event]
        self.balls[i] = w1
        return []


class _Plane:
    """A face's plane as float triples: the signed distance test of every step, without numpy's
    per-call cost on 3-vectors."""

    __slots__ = ('normal', 'offset')

    def __init__(self, normal: tuple[float, float, float], offset: float) -> None:
        self.normal, self.offset = normal, offset

    @classmethod
    def of(cls, surface: Surface) -> _Plane:
        n = surface.normal.tolist()
        return cls((n[0], n[1], n[2]), float(surface.normal @ surface.point))

    def distance(self, b: list[float]) -> float:
        """n . (b - point)."""
        n = self.normal
        return n[0] * b[0] + n[1] * b[1] + n[2] * b[2] - self.offset


class _StrikerReach:
    """Whether a ball can meet the striker within the next few physics steps, from the chain's
    tool origin alone (a bound, so a ball it calls far is one the face test would not touch).

    The face is rigid in the last link: its points lie within ``rho`` of the tool origin T. A
    joint i turning by dq_i moves a point x by at most |dq_i| |x - o_i|, and |x - o_i| <=
    ``lever[i]`` = the chain's lengths outboard of joint i + rho, whatever the configuration.
    Over a time s under constant qdd, joint i turns by at most s (|qd_i| + s |qdd_i|), the ball
    moves by at most s |v| + g s^2 / 2. Far: |b - T| - rho - radius - both > ``MARGIN``.
    """

    MARGIN = 0.02   # m: the face's datasheet and the chain's parameter file may differ a little

    def __init__(self, chain, surface: Callable[[Array], Surface]) -> None:
        lengths = [float(np.linalg.norm(j.offset)) for j in chain.joints]
        tool = float(np.linalg.norm(chain.tool_offset))
        fc = float_chain(chain)
        rho = 0.0
        for q in np.random.default_rng(0).uniform(-np.pi, np.pi, size=(64, chain.dof)):
            s = surface(q)
            corner = float(np.hypot(*s.half_size))
            rho = max(rho, float(np.linalg.norm(s.point - fc.frames(q).tool_origin)) + corner)
        self.rho = rho
        self.lever = [sum(lengths[k] for k in range(i + 1, len(lengths))) + tool + rho
                      for i in chain.active]

    def near(self, tool_origin: tuple[float, float, float], qd: Array, qdd: Array, s: float,
             balls: Array, radius: float) -> list[bool]:
        """Per ball (rows x, y, z, vx, vy, vz): whether it may meet the face within s."""
        face = sum(lever * s * (abs(v) + s * abs(a))
                   for lever, v, a in zip(self.lever, qd.tolist(), qdd.tolist()))
        slack = self.rho + radius + face + 0.5 * GRAVITY * s * s + self.MARGIN
        tx, ty, tz = tool_origin
        near = []
        for x, y, z, vx, vy, vz in balls.tolist():
            reach = slack + s * math.sqrt(vx * vx + vy * vy + vz * vz)
            near.append((x - tx) ** 2 + (y - ty) ** 2 + (z - tz) ** 2 <= reach * reach)
        return near


__all__ = ['ArmParameters', 'RigidBodyWorld', 'load_arm_parameters']
