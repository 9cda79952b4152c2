"""The wall law as a racket reference over time (Nakashima et al., eqs. 11-29), shaped for the arm.
No ROS.

Per control tick, from the ball state (p_b, v_b) at time t:

1. ``WallLaw.command`` (wall_law.py): the prediction of eqs. (27)-(29), the orientation of eqs.
(15)-(26)
   with the paddle/wall phase latch, the mirror gain k_h of eq. (11) (height loop).
2. Eq. (11) for the ball *centre* (x_hat, y_b, p_h - k_h (z_b - p_h)), whose derivatives along the
flight
   are (0, v_by, -k_h v_bz) and (0, 0, k_h g) (eq. 13).
3. The racket-surface offset: the ball centre touches the face when it is d = r + thickness / 2
along
   the normal n from the racket centre, so p_R = p_ball,mirror - d n(theta_Rx, theta_Ry); then the
   centre of a ball on the hitting plane z = p_h meets the face exactly there.
4. Shaping: x_hat, theta_Rx and theta_Ry jump once per flight (right after each hit the prediction
   targets the next hit). At each new flight (the predicted time to the hit grows by more than
   ``new_flight_jump``) they move from where the reference was to the live command along a quintic
   smoothstep over ``ramp_time`` (zero rate and acceleration at both ends: peak rate 1.875 D / T,
   peak acceleration 5.77 D / T^2 for a jump D). After the ramp they follow the command as it is
   refined.
5. The racket centre is kept in a box of half side ``workspace`` around (x_bd, y_bd) and above
``z_min``.
6. Racket recoil (ours; ``ball_mass`` 0 is the paper's Assumption 3): at each new flight the law's e
   becomes the effective coefficient of racket_recoil.py for the arm's effective mass at the current
   joint reference (e = 0.84 -> ~0.830). Without it x_b settles ~2 cm beyond x_bd in MuJoCo.
7. Trim (ours; ``trim_gain`` 0 is the paper's law): a per-hit integrator on the hit point and the
apex,
   for the model errors left (eq. (20)'s loop is proportional, so any leaves a steady offset). After
   every flight that met the wall the aim moves against the error of the estimated hit point (the
   last x_hat, y_hat before the hit) and of the flight's apex: aim -= trim_gain (measured - target),
   each error clipped to +-trim_step, the aim kept within +-trim_limit of the target. The estimate
   used is the last one of a ball *past the wall and falling* (no wall ahead, v_z < 0), and each is
   used once: right after a hit the observer's first post-impact states can make the predicted time
   to the hit jump more than once (a second "new flight" 10-25 ms after the hit), and a trim from
   those states (ball still rising toward the wall, its estimate unsettled) kicked the aim by up to
   trim_gain x trim_step, on average toward -x and a higher apex.

The result is a PoseReference; :meth:`WallReference.joint` converts it to a joint reference (IK warm
started from the previous solution, eq. 3). With no ball (or a ball that fell below the hitting
plane) the racket waits level under (x_bd, y_bd) with its face on the hitting plane (the ready
pose).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from juggler_control.racket_recoil import effective_restitution, racket_effective_mass
from juggler_control.racket_reference import JointReference, PoseReference, joint_reference
from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_control.wall_law import (
    HitCommand,
    HitPrediction,
    Unreachable,
    WallLaw,
    predict_hit,
    racket_position_reference,
)
from juggler_description.wall_arm_kinematics import (
    WallArm,
    default_wall_arm,
    inverse_kinematics,
    normal_from_angles,
)
from juggler_interfaces.ballistics import apex_height

Array = np.ndarray


@dataclass(frozen=True)
class ReferenceConfig:
    """Shaping and safety of the racket reference (units in the names' comments)."""

    ramp_time: float = 0.15  # s: once-per-flight jumps of x_hat, theta_Rx, theta_Ry ramp over this
    new_flight_jump: float = (
        0.05  # s: predicted time to the hit growing by more than this = a new flight
    )
    ball_radius: float = 0.02  # m
    workspace: float = (
        0.20  # m: half side of the (x, y) box around (x_bd, y_bd) for the racket centre
    )
    z_min: float = 0.10              # m: lowest racket centre
    lost_below: float = 0.05         # m: a falling ball this far under p_h is lost -> ready pose
    ball_mass: float = 0.0027  # kg, for the racket recoil (0: off, the paper's Assumption 3)
    trim_gain: float = (
        0.3  # per-hit integral gain on the hit point / apex errors (0: off, the paper)
    )
    trim_step: float = 0.02          # m: errors clipped to this before integrating
    trim_limit: float = 0.10         # m: largest aim offset


def smoothstep(s: float) -> tuple[float, float, float]:
    """Quintic 10 s^3 - 15 s^4 + 6 s^5 on [0, 1] (clamped outside) and its first two derivatives in
    s."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (s**3 * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) ** 2,
            60.0 * s * (1.0 - s) * (1.0 - 2.0 * s))


class FlightRamp:
    """A vector reference that ramps from its value at :meth:`start` to a (moving) target over
    ramp_time: v(t) = v0 + S((t - t0) / T) (target(t) - v0), S the quintic smoothstep; rate and
    acceleration are
    S' / T and S'' / T^2 times (target - v0) (the target's own drift is slow and left out)."""

    def __init__(self, ramp_time: float, initial: Array) -> None:
        if ramp_time <= 0.0:
            raise ValueError(f'ramp_time must be positive, got {ramp_time}')
        self.ramp_time = ramp_time
        self.origin = np.asarray(initial, dtype=float).copy()
        self.t0 = -math.inf
        self.value = self.origin.copy()

    def start(self, t: float) -> None:
        """Ramp from the current value, starting at t."""
        self.origin, self.t0 = self.value.copy(), t

    def __call__(self, t: float, target: Array) -> tuple[Array, Array, Array]:
        s, ds, dds = smoothstep((t - self.t0) / self.ramp_time)
        delta = np.asarray(target, dtype=float) - self.origin
        self.value = self.origin + s * delta
        return self.value.copy(), ds / self.ramp_time * delta, dds / self.ramp_time**2 * delta


def normal_angle_jacobian(theta_rx: float, theta_ry: float, h: float = 1e-6) -> Array:
    """3x2: dn / d(theta_Rx, theta_Ry) of the face normal, by central differences."""
    cols = []
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        cols.append((normal_from_angles(theta_rx + e[0], theta_ry + e[1])
                     - normal_from_angles(theta_rx - e[0], theta_ry - e[1])) / (2.0 * h))
    return np.column_stack(cols)


class WallReference:
    """WallLaw + eq. (11) + surface offset + per-flight shaping -> racket pose and joint
    references."""

    def __init__(
        self, law: WallLaw, arm: WallArm | None = None, config: ReferenceConfig | None = None
    ) -> None:
        self.law = law
        self.arm = default_wall_arm() if arm is None else arm
        self.config = ReferenceConfig() if config is None else config
        p = law.params
        #: ball centre -> racket centre along the normal when the ball touches the face
        self.offset = self.config.ball_radius + 0.5 * self.arm.racket_thickness
        self.ramp = FlightRamp(self.config.ramp_time, [p.x_bd, 0.0, 0.0])
        self.dynamics = SerialChainDynamics(self.arm.chain)
        self.command: HitCommand | None = None
        self.target = law.params  # what the user asked for; law.params is the trimmed aim
        self.trim = np.zeros(3)                     # aim offsets: x_bd, y_bd, apex_height
        self._time_to_hit: float | None = None
        self._last: tuple[HitPrediction, float] | None = (
            None  # last prediction of this flight, its apex
        )
        self._met_wall = False
        self._q: Array | None = None
        self.tracking = False

    # --- pose -------------------------------------------------------------------------------------
    def ready_pose(self) -> PoseReference:
        """Racket level under (x_bd, y_bd), face on the hitting plane, at rest."""
        p = self.target
        zero = np.zeros(5)
        return PoseReference(np.array([p.x_bd, p.y_bd, p.p_h - self.offset, 0.0, 0.0]), zero, zero)

    def _lost(self, p_b: Array, v_b: Array) -> bool:
        return float(p_b[2]) < self.law.params.p_h - self.config.lost_below and float(v_b[2]) < 0.0

    def pose(self, t: float, p_b: Array | None, v_b: Array | None) -> PoseReference:
        """The racket pose reference at time t for the ball state (p_b, v_b) at t (None: no
        ball)."""
        if p_b is None or v_b is None or self._lost(p_b, v_b):
            self._reset()
            return self.ready_pose()
        p_b, v_b = np.asarray(p_b, float), np.asarray(v_b, float)
        p = self.law.params
        try:
            pred = predict_hit(p_b, v_b, p)
            new_flight = (
                self._time_to_hit is None
                or pred.time > self._time_to_hit + self.config.new_flight_jump
            )
            if pred.time > 0.0:
                if new_flight:
                    self._after_flight()
                    self.ramp.start(t)
                    self._met_wall = False
                cmd = self.law.command(p_b, v_b)
                self._met_wall |= pred.wall_ahead
                self.command, self._time_to_hit = cmd, pred.time
                if self._met_wall and not pred.wall_ahead and v_b[2] < 0.0:
                    self._last = (
                        pred,
                        apex_height(p_b[2], v_b[2], p.gravity),
                    )  # past the wall, falling
        except Unreachable:
            pass
        if self.command is None:
            return self.ready_pose()
        self.tracking = True
        cmd = self.command
        shaped, rate, acc = self.ramp(t, [cmd.x_hat, cmd.theta_rx, cmd.theta_ry])
        pos, vel, accel = racket_position_reference(p_b, v_b, float(shaped[0]), cmd.k_h, p)
        vel[0], accel[0] = rate[0], acc[0]
        n = normal_from_angles(shaped[1], shaped[2])
        dn = normal_angle_jacobian(shaped[1], shaped[2])
        pos, vel, accel = (
            pos - self.offset * n,
            vel - self.offset * dn @ rate[1:],
            accel - self.offset * dn @ acc[1:],
        )
        x = np.concatenate([pos, shaped[1:]])
        xd = np.concatenate([vel, rate[1:]])
        xdd = np.concatenate([accel, acc[1:]])
        return self._limited(x, xd, xdd)

    def _after_flight(self) -> None:
        """Steps 6 and 7 of the module docstring, at the start of a new flight (the last one just
        ended)."""
        self._recoil()
        self._trim()

    def _trim(self) -> None:
        """Step 7 of the module docstring."""
        c, target = self.config, self.target
        if c.trim_gain <= 0.0 or self._last is None or not (self._met_wall and self.law.wall_phase):
            return
        pred, apex = self._last
        self._last = None  # one trim per flight that reached the racket from the wall
        err = np.array([pred.position[0] - target.x_bd, pred.position[1] - target.y_bd,
                        0.0 if target.apex_height is None else apex - target.apex_height])
        self.trim = np.clip(self.trim - c.trim_gain * np.clip(err, -c.trim_step, c.trim_step),
                            -c.trim_limit, c.trim_limit)
        apex_aim = None if target.apex_height is None else target.apex_height + self.trim[2]
        self.law.params = replace(self.law.params, x_bd=target.x_bd + self.trim[0],
                                  y_bd=target.y_bd + self.trim[1], apex_height=apex_aim)

    def _recoil(self) -> None:
        """Step 6 of the module docstring."""
        if self.config.ball_mass > 0.0 and self._q is not None:
            mass = racket_effective_mass(self._q, self.arm, self.dynamics)
            self.law.params = replace(
                self.law.params, e=effective_restitution(self.target.e, self.config.ball_mass, mass)
            )

    def _limited(self, x: Array, xd: Array, xdd: Array) -> PoseReference:
        p, c = self.target, self.config
        lo = np.array([p.x_bd - c.workspace, p.y_bd - c.workspace, c.z_min])
        hi = np.array([p.x_bd + c.workspace, p.y_bd + c.workspace, math.inf])
        out = (x[:3] < lo) | (x[:3] > hi)
        x[:3] = np.clip(x[:3], lo, hi)
        xd[:3][out], xdd[:3][out] = 0.0, 0.0
        return PoseReference(x, xd, xdd)

    def _reset(self) -> None:
        if self.tracking:
            self.ramp = FlightRamp(self.config.ramp_time, [self.law.params.x_bd, 0.0, 0.0])
        # (the flight's last estimate stays: right after a hit the observer still extrapolates the
        # ball below the plane for a vision delay, and that flight's trim is still due)
        self.command, self._time_to_hit, self.tracking = None, None, False

    # --- joints
    # -------------------------------------------------------------------------------------
    def joint(
        self, t: float, p_b: Array | None, v_b: Array | None
    ) -> tuple[JointReference, PoseReference]:
        """Joint reference (eq. 3 inverted, IK warm-started from the last solution) and the pose it
        came from. Raises ValueError if the IK fails (the caller holds its last reference)."""
        if self._q is None:
            self._q = inverse_kinematics(self.ready_pose().x, None, self.arm)
        pose = self.pose(t, p_b, v_b)
        ref = joint_reference(pose, self._q, self.arm)
        self._q = ref.q
        return ref, pose


__all__ = ['FlightRamp', 'ReferenceConfig', 'WallReference', 'normal_angle_jacobian', 'smoothstep']
