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
  of a numpy world that must keep up with the wall clock in real time. No joint range stops
  and no friction beyond the datasheet's viscous ``damping``.
* **Balls**: eq. (2)'s exact flight (``juggler_interfaces.ballistics.predict_ball``) between
  impacts; no drag, no spin, balls do not meet each other or the arm's links.
* **Impacts**: eq. (3) (``ballistics.impact_velocity``) with the striking face of
  ``juggler_description.striker_surface`` (the paddle of eq. (5), the racket) and the robot's
  fixed surfaces (the wall), and the floor plane. In each physics step a ball whose centre was in
  front of a face at the step's start, is within a ball radius of it at the end, moving into it,
  and projects onto the face, touches it at the time the signed distance crosses the radius
  (linear in the step, the face's pose interpolated in joint space); its velocity jumps by eq. (3)
  with the face's material-point velocity there (``serial_chain.geometric_jacobian``), and it flies
  on for the rest of the step. A ball slower than ``REST_SPEED`` into the floor comes to rest on
  it (no stream of ever smaller bounces).
* **Exposures**: ``on_step`` (if set) is called after every physics step with the world time,
  so a camera can take the balls' state at its own exposure instants.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from juggler_description.buehgler_kinematics import buehgler_chain, load_arm_datasheet
from juggler_description.chain_dynamics import ChainDynamics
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
        self.torque_max = params.torque_max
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
        self._surface_cache: list[tuple[bytes, list[Surface]]] = [(b'', [])]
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
        tau = np.asarray(torques, float).reshape(-1)
        if tau.shape[0] != len(self.joint_names) or not np.all(np.isfinite(tau)):
            raise ValueError(f'expected {len(self.joint_names)} finite torques, got {torques!r}')
        return np.clip(tau, -self.torque_max, self.torque_max)

    def step(self, torques: Array, n_steps: int = 1) -> list[ImpactEvent]:
        """Apply ``torques`` for ``n_steps`` physics steps; the impacts in them, in time order."""
        self.tau = self.clamp_torques(torques)
        h = self.timestep
        events: list[ImpactEvent] = []
        qdd = self.dynamics.forward_dynamics(self.q, self.qd, self.tau)
        for _ in range(n_steps):
            q0, qd0 = self.q, self.qd
            self.qd = qd0 + h * qdd
            self.q = q0 + h * self.qd
            t0 = self.time
            self.steps += 1
            flying = np.flatnonzero(self.active & ~self.resting)
            if flying.size:
                before = self._surfaces(q0)
                after = self._surfaces(self.q)
                for i in flying:
                    events += self._fly(int(i), t0, q0, self.q, before, after)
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
    def _surfaces(self, q: Array) -> list[Surface]:
        """Each face at joint positions q (the last two q's kept: a step's end is the next
        one's start)."""
        key = q.tobytes()
        for k, faces in self._surface_cache:
            if k == key:
                return faces
        faces = [face.surface(q) for face in self.faces]
        self._surface_cache = [self._surface_cache[-1], (key, faces)]
        return faces

    def _fly(self, i: int, t0: float, q0: Array, q1: Array, before: list[Surface],
             after: list[Surface]) -> list[ImpactEvent]:
        """Ball ``i`` through the step from t0 (arm q0 -> q1, the faces ``before`` and
        ``after``): flight, at most one impact."""
        h, w0 = self.timestep, self.balls[i]
        w1 = predict_ball(w0, h)
        for face, s0, s1 in zip(self.faces, before, after):
            d0 = float(s0.normal @ (w0[:3] - s0.point))
            d1 = float(s1.normal @ (w1[:3] - s1.point)) - self.radius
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
            after = impact_velocity(w[3:], v, s.normal, face.restitution)
            event = ImpactEvent(i, t0 + frac * h, t0 + frac * h, face.body, face.body, -1,
                                point, s.normal.copy(), w[3:].copy(), after, v, v)
            if not face.moving and float(s.normal @ after) < REST_SPEED:
                self.balls[i] = np.concatenate([w[:3], np.zeros(3)])
                self.resting[i] = True
                return [event]
            self.balls[i] = predict_ball(np.concatenate([w[:3], after]), (1.0 - frac) * h)
            return [event]
        self.balls[i] = w1
        return []


__all__ = ['ArmParameters', 'RigidBodyWorld', 'load_arm_parameters']
