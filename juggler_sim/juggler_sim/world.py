"""Physics core of the simulated juggler: arm, balls, impacts, ground truth (MuJoCo, no ROS).

:class:`SimWorld` wraps one ``MjModel``/``MjData`` built by :mod:`juggler_sim.scene`.

* ``step(torques, n_steps)`` applies joint torques (clamped to the actuators' ``ctrlrange``, i.e.
  the datasheet torque limits) for ``n_steps`` physics steps and returns the impact events that
  completed during them.
* Balls are spawned, perturbed and parked (out of play) at run time. A parked ball sits at its own
  place far from the robot with its contacts switched off (``contype = conaffinity = 0``) and
  gravity compensated (``body_gravcomp = 1``), so it neither moves nor touches anything and costs
  nothing in collision detection; renderers hide it (see :attr:`BallStates.active`).
* Impacts: every physics step is ``mj_step1`` (positions, velocities, collision) then
  ``mj_step2`` (forces, integration), which for the Euler integrator is exactly ``mj_step``. A
  ball contact that is new in ``mj_step1`` is an impact *onset*: the ball's and the hit body's
  velocities are recorded there, before the contact force acts. The after-velocities are taken
  right after the last step in which the contact pushed (normal force > 0), and the event is
  reported when the contact ends (or, for a ball resting on something, once the contact has lasted
  ``max_contact_duration``; then ``ended`` is False).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco  # noqa: E402  (scene selected the GL backend before the first import)
import numpy as np

from .arm_parameters import apply_arm_parameters  # noqa: E402
from .scene import BALL_RADIUS, SceneOptions, ball_name, build_model, park_position  # noqa: F401 (re-export)
from .world_state import BallStates, ImpactEvent, JointState  # noqa: F401 (re-export)


@dataclass
class _Contact:
    """A ball contact being tracked between onset and end."""

    event: ImpactEvent
    body_id: int
    local_point: np.ndarray
    reported: bool = False
    index: int = -1    # index in d.contact while the contact set is unchanged


@dataclass
class _BallIndex:
    qpos: np.ndarray   # (N, 3) qpos indices of the centres
    quat: np.ndarray   # (N, 4) qpos indices of the orientations
    dof: np.ndarray    # (N, 6) dof indices (lin world, ang local)
    body: np.ndarray   # (N,)
    geom: np.ndarray   # (N,)
    contype: int = 1
    conaffinity: int = 3
    of_geom: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # geom id -> ball id


class SimWorld:
    """The simulated robot, balls and floor.

    Args:
        options: scene options (robot, number of balls, restitution, ...).
        seed: seed of :attr:`rng` (ball start jitter; available to callers for perturbations).
        spawn_balls: start with every ball at its default start position at rest (else parked).
        ball_start_jitter: standard deviation of a random offset of the start positions (m).
        max_contact_duration: a contact lasting longer is reported as a (resting) event (s).
    """

    def __init__(self, options: SceneOptions = SceneOptions(), seed: int = 0,
                 spawn_balls: bool = True, ball_start_jitter: float = 0.0,
                 max_contact_duration: float = 0.05, arm_parameters: str = ''):
        self.options = options
        self.robot = options.robot_description
        self.seed = seed
        self.ball_start_jitter = ball_start_jitter
        self.max_contact_duration = max_contact_duration
        self.model = build_model(options.with_(cameras=False))
        self.joint_names = tuple(self.robot.joint_names)
        self.data = mujoco.MjData(self.model)
        if arm_parameters:  # a rig that differs from the nominal files (juggler calibrate perturb)
            apply_arm_parameters(self.model, self.robot.name, self.joint_names, arm_parameters)
            mujoco.mj_setConst(
                self.model, self.data
            )  # derived masses and weights of the new inertials
        m = self.model
        self._arm_qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in self.joint_names])
        self._arm_dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in self.joint_names])
        act = np.array([m.actuator(a).id for a in self.robot.actuator_names])
        if not np.array_equal(act, np.arange(len(act))):
            raise ValueError('robot actuators must be the first actuators, in joint order')
        self._n_act = len(act)
        #: (n, 2) torque limits [min, max] (N m), the actuators' ctrlrange
        self.torque_limits = m.actuator_ctrlrange[:self._n_act].copy()
        self._tau_min = self.torque_limits[:, 0].copy()
        self._tau_max = self.torque_limits[:, 1].copy()
        n = options.n_balls
        qa = np.array([m.jnt_qposadr[m.joint(ball_name(i)).id] for i in range(n)], int)
        da = np.array([m.jnt_dofadr[m.joint(ball_name(i)).id] for i in range(n)], int)
        geoms = np.array([m.geom(ball_name(i)).id for i in range(n)], int)
        of_geom = np.full(m.ngeom, -1, int)
        of_geom[geoms] = np.arange(n)
        self._balls = _BallIndex(
            qpos=(qa[:, None] + np.arange(3)).reshape(n, 3),
            quat=(qa[:, None] + np.arange(3, 7)).reshape(n, 4),
            dof=(da[:, None] + np.arange(6)).reshape(n, 6),
            body=np.array([m.body(ball_name(i)).id for i in range(n)], int),
            geom=geoms,
            contype=int(m.geom_contype[geoms[0]]) if n else 1,
            conaffinity=int(m.geom_conaffinity[geoms[0]]) if n else 3,
            of_geom=of_geom)
        self._categories = []
        surfaces = dict(self.robot.surface_categories)
        for g in range(m.ngeom):
            name = m.geom(g).name
            if of_geom[g] >= 0:
                self._categories.append('ball')
            else:
                self._categories.append(surfaces.get(name, 'arm'))
        self._geom_names = [m.geom(g).name for g in range(m.ngeom)]
        self._jacp = np.zeros((3, m.nv))
        self._pyramidal = m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self.reset(seed)

    # -------------------------------------------------------------------------------- basics

    @property
    def time(self) -> float:
        """Sim time (s)."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics step (s)."""
        return float(self.model.opt.timestep)

    @property
    def n_balls(self) -> int:
        return self.options.n_balls

    def reset(self, seed: int | None = None) -> None:
        """Time 0, arm at rest in the home pose, balls at their start positions (or parked)."""
        if seed is not None:
            self.seed = seed
        self.rng = np.random.default_rng(self.seed)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._arm_qpos] = self.robot.home_q
        self._contacts: dict[tuple[int, int], _Contact] = {}
        self._open: list[_Contact] = []      # tracked contacts not reported yet
        self._pushed: list[_Contact] = []    # open contacts that pushed in the last step
        self._sig = b''                      # contact geom pairs of the last mj_step1
        self._active = np.zeros(self.n_balls, bool)
        self.reset_balls()
        mujoco.mj_forward(self.model, self.data)

    # -------------------------------------------------------------------------------- arm

    def set_arm_state(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Teleport the arm to joint positions ``q`` (rad) and velocities ``qd`` (rad/s, default
        0)."""
        self.data.qpos[self._arm_qpos] = np.asarray(q, float)
        self.data.qvel[self._arm_dof] = 0.0 if qd is None else np.asarray(qd, float)
        mujoco.mj_forward(self.model, self.data)

    def joint_state(self) -> JointState:
        """Arm joint positions, velocities and the torque applied in the last step."""
        d = self.data
        return JointState(self.joint_names, d.qpos[self._arm_qpos].copy(),
                          d.qvel[self._arm_dof].copy(), d.actuator_force[:self._n_act].copy())

    def clamp_torques(self, torques: np.ndarray) -> np.ndarray:
        """Torques clipped to the actuator limits (raises on wrong length or non-finite values)."""
        tau = np.asarray(torques, float).reshape(-1)
        # a sum of finite numbers this small is finite: one cheap check for NaN and inf
        if tau.shape[0] != self._n_act or not math.isfinite(tau.sum()):
            raise ValueError(f'expected {self._n_act} finite torques, got {torques!r}')
        return np.minimum(np.maximum(tau, self._tau_min), self._tau_max)

    def step(self, torques: np.ndarray, n_steps: int = 1) -> list[ImpactEvent]:
        """Apply ``torques`` (N m, joint order; clamped to the limits) for ``n_steps`` steps.

        Returns the impact events reported during these steps, in time order.
        """
        m, d = self.model, self.data
        d.ctrl[:self._n_act] = self.clamp_torques(torques)
        events: list[ImpactEvent] = []
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        for _ in range(n_steps):
            step1(m, d)
            if d.ncon or self._contacts:
                self._before_forces(events)
                step2(m, d)
                self._after_forces()
            else:
                step2(m, d)
        return events

    # -------------------------------------------------------------------------------- balls

    def ball_start_position(self, ball_id: int) -> np.ndarray:
        """Default start position of ball ``ball_id`` (m, world), without jitter."""
        return (np.asarray(self.robot.ball_start, float)
                + np.array([self.robot.ball_spacing * ball_id, 0.0, 0.0]))

    def reset_balls(self) -> None:
        """Every ball back to its start position at rest (plus jitter), in play."""
        for i in range(self.n_balls):
            p = self.ball_start_position(i)
            if self.ball_start_jitter > 0:
                p = p + self.rng.normal(0.0, self.ball_start_jitter, 3)
            self.spawn_ball(i, p)

    def spawn_ball(self, ball_id: int, position: np.ndarray,
                   velocity: np.ndarray = (0.0, 0.0, 0.0)) -> None:
        """Put ball ``ball_id`` in play at ``position`` (m) with ``velocity`` (m/s), no spin."""
        self._check_ball(ball_id)
        b, m, d = self._balls, self.model, self.data
        self._forget_contacts(ball_id)
        d.qpos[b.qpos[ball_id]] = np.asarray(position, float)
        d.qpos[b.quat[ball_id]] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[b.dof[ball_id]] = 0.0
        d.qvel[b.dof[ball_id, :3]] = np.asarray(velocity, float)
        m.geom_contype[b.geom[ball_id]] = b.contype
        m.geom_conaffinity[b.geom[ball_id]] = b.conaffinity
        m.body_gravcomp[b.body[ball_id]] = 0.0
        self._active[ball_id] = True

    def park_ball(self, ball_id: int) -> None:
        """Take ball ``ball_id`` out of play (no contacts, no gravity, far away, at rest)."""
        self._check_ball(ball_id)
        b, m, d = self._balls, self.model, self.data
        self._forget_contacts(ball_id)
        d.qpos[b.qpos[ball_id]] = park_position(ball_id)
        d.qpos[b.quat[ball_id]] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[b.dof[ball_id]] = 0.0
        m.geom_contype[b.geom[ball_id]] = 0
        m.geom_conaffinity[b.geom[ball_id]] = 0
        m.body_gravcomp[b.body[ball_id]] = 1.0
        self._active[ball_id] = False

    def perturb_ball(self, ball_id: int, delta_v: np.ndarray) -> None:
        """Add ``delta_v`` (m/s, world) to the velocity of ball ``ball_id`` (must be in play)."""
        self._check_ball(ball_id)
        if not self._active[ball_id]:
            raise ValueError(f'ball {ball_id} is parked')
        self.data.qvel[self._balls.dof[ball_id, :3]] += np.asarray(delta_v, float)

    def ball_states(self) -> BallStates:
        """Ground-truth positions and velocities of all balls (copies)."""
        d, b = self.data, self._balls
        return BallStates(d.qpos[b.qpos], d.qvel[b.dof[:, :3]], self._active.copy())

    def _check_ball(self, ball_id: int) -> None:
        if not 0 <= ball_id < self.n_balls:
            raise ValueError(f'no ball {ball_id}: the scene has {self.n_balls}')

    def _forget_contacts(self, ball_id: int) -> None:
        for key in [k for k in self._contacts if k[0] == ball_id or
                    (self._balls.of_geom[k[1]] == ball_id)]:
            del self._contacts[key]
        self._open = [r for r in self._contacts.values() if not r.reported]
        self._pushed = [r for r in self._pushed if r in self._open]
        # never equal to a step's signature: the next step matches every contact again (b'' was
        # equal to a contact-free step's, leaving an ended contact open at a stale index)
        self._sig = None

    # -------------------------------------------------------------------------------- impacts

    def point_velocity(self, body: str, point: np.ndarray) -> np.ndarray:
        """Velocity (m/s, world) of the material point of ``body`` now at ``point`` (m, world)."""
        return self._point_velocity(self.model.body(body).id, np.asarray(point, float))

    def _point_velocity(self, body_id: int, point: np.ndarray) -> np.ndarray:
        if body_id == 0:
            return np.zeros(3)
        mujoco.mj_jac(self.model, self.data, self._jacp, None, point, body_id)
        return self._jacp @ self.data.qvel

    def _before_forces(self, events: list[ImpactEvent]) -> None:
        """After mj_step1: update after-velocities, detect onsets and ends of ball contacts."""
        d = self.data
        t = float(d.time)
        if self._pushed:  # these pushed in the previous step: this (pre-step) state is "after"
            for rec in self._pushed:
                self._record_after(rec, t)
            self._pushed.clear()
        ncon = d.ncon
        sig = d.contact.geom.tobytes() if ncon else b''
        if sig != self._sig:  # the set (or order) of contacts changed
            self._sig = sig
            self._match_contacts(ncon, t, events)
        if self._open:
            for rec in self._open:
                if t - rec.event.time >= self.max_contact_duration:
                    rec.event.ended = False
                    rec.reported = True
                    events.append(rec.event)
            self._open = [r for r in self._open if not r.reported]

    def _match_contacts(self, ncon: int, t: float, events: list[ImpactEvent]) -> None:
        """Pair the current contacts with the tracked ones: new ones are onsets, lost ones ends."""
        b = self._balls
        for rec in self._contacts.values():
            rec.index = -1
        if ncon:
            geoms = self.data.contact.geom
            for i in range(ncon):
                g1, g2 = int(geoms[i, 0]), int(geoms[i, 1])
                for ball_geom, other, sign in ((g1, g2, -1.0), (g2, g1, 1.0)):
                    ball = int(b.of_geom[ball_geom])
                    if ball < 0:
                        continue
                    rec = self._contacts.get((ball, other))
                    if rec is None:
                        rec = self._contacts[(ball, other)] = self._onset(ball, other, i, sign, t)
                    rec.index = i
        for key in [k for k, r in self._contacts.items() if r.index < 0]:
            rec = self._contacts.pop(key)
            if not rec.reported:
                events.append(rec.event)
        self._open = [r for r in self._contacts.values() if not r.reported]

    def _record_after(self, rec: _Contact, t: float) -> None:
        d, ev = self.data, rec.event
        ev.ball_velocity_after = d.qvel[self._balls.dof[ev.ball_id, :3]].copy()
        xpos, xmat = d.xpos[rec.body_id], d.xmat[rec.body_id].reshape(3, 3)
        ev.body_velocity_after = self._point_velocity(rec.body_id, xpos + xmat @ rec.local_point)
        ev.end_time = t

    def _onset(self, ball: int, other: int, i: int, sign: float, t: float) -> _Contact:
        m, d, b = self.model, self.data, self._balls
        con = d.contact[i]
        point = con.pos.copy()
        normal = sign * con.frame[:3]
        body_id = int(m.geom_bodyid[other])
        v_ball = d.qvel[b.dof[ball, :3]].copy()
        v_body = self._point_velocity(body_id, point)
        xpos, xmat = d.xpos[body_id], d.xmat[body_id].reshape(3, 3)
        other_ball = int(b.of_geom[other])
        ev = ImpactEvent(ball_id=ball, time=t, end_time=t, body=self._categories[other],
                         geom=self._geom_names[other], other_ball_id=other_ball,
                         point=point, normal=normal, ball_velocity_before=v_ball,
                         ball_velocity_after=v_ball.copy(), body_velocity=v_body,
                         body_velocity_after=v_body.copy())
        return _Contact(ev, body_id, xmat.T @ (point - xpos))

    def _after_forces(self) -> None:
        """After mj_step2: note which open (unreported) contacts pushed in this step."""
        if not self._open:
            return
        d = self.data
        adr = d.contact.efc_address
        dims = d.contact.dim
        force = d.efc_force
        for rec in self._open:
            a = int(adr[rec.index])
            if a < 0:
                continue
            k = int(dims[rec.index])
            n_rows = 1 if k == 1 else (2 * (k - 1) if self._pyramidal else k)
            if force[a:a + n_rows].max() > 0.0:
                self._pushed.append(rec)


__all__ = ['BallStates', 'ImpactEvent', 'JointState', 'SimWorld']
