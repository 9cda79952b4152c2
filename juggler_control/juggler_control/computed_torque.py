"""Joint torque controller: computed torque (inverse dynamics + PD) on an arm model. No ROS imports.

One controller for every arm: the Buehgler (ArmDynamics, the default) and any serial chain such
as the wall arm in joint space (SerialChainDynamics, eq. 1 of Nakashima et al. inverted).

Section 2.4 of Rizzi & Koditschek 1992: the one-juggle worked with decoupled PD around the
mirror-law trajectory; the two-juggle needed "an inverse dynamics scheme that matches exactly our
model of the robot's Lagrangian dynamics". Both are here:

    computed torque:  tau = M(q) (qdd_ref + Kp (q_ref - q) + Kd (qd_ref - qd)) + C(q, qd) qd + g(q)
    + D qd + Fc tanh((qd_ref + lambda (q_ref - q)) / v_s)
    pd_only:          tau = Kp_t (q_ref - q) + Kd_t (qd_ref - qd) + g(q)

With an exact model, computed torque makes every joint's error obey e'' + Kd e' + Kp e = 0
(decoupled, independent of the configuration). The Coulomb friction Fc of the parameter file
(identified by ``juggler calibrate arm``; zero in the nominal datasheets) is a feedforward at the
reference velocity and the position error, smoothed over v_s (``coulomb_friction`` argues each
choice). pd_only keeps
gravity compensation (only g(q), the best-known part of the model: without it the paddle rod sags
by g/Kp) and uses fixed torque gains Kp_t = m_jj Kp, Kd_t = m_jj Kd with m_jj the diagonal of M
at the nominal pose (default the Buehgler's paddle level, q = (0, -pi/2, 0)), so both modes have
the same bandwidth there.

Reference safety: q_ref is clamped into [min + margin, max - margin] of the datasheet's joint range;
on a clamped joint qd_ref and qdd_ref are zeroed, so the reference is a consistent "stop at the
margin" rather than a position that is held while its velocity still points into the limit. The
final torque is clipped to the datasheet's motor limits (flags tell the caller what happened).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.coulomb_friction import (
    DEFAULT_COULOMB_ERROR_RATE,
    DEFAULT_COULOMB_SMOOTHING,
    coulomb_compensation,
)
from juggler_description.buehgler_kinematics import default_datasheet

Array = np.ndarray

#: The paddle-level pose at which pd_only's torque gains are matched to the computed-torque gains.
NOMINAL_POSE = np.array([0.0, -0.5 * math.pi, 0.0])


#: Default error dynamics: natural frequency (rad/s) and damping ratio of every joint. 40 rad/s
#: settles in ~0.1 s, well inside the ~0.3 s a ball falls from its apex, yet far below the 500 Hz
#: control rate.
DEFAULT_NATURAL_FREQUENCY = 40.0
DEFAULT_DAMPING_RATIO = 1.0
#: The reference is kept this far (rad) inside the datasheet's joint range.
DEFAULT_JOINT_MARGIN = 0.05


@dataclass(frozen=True)
class TrackingGains:
    """Per-joint error-dynamics gains e'' + Kd e' + Kp e = 0: kp (1/s^2), kd (1/s).

    Defaults (three joints, the Buehgler): Kp = w^2, Kd = 2 zeta w with w = 40 rad/s, zeta = 1
    (critically damped); see :meth:`from_frequency` for other bandwidths and joint counts.
    """

    kp: tuple[float, ...] = (DEFAULT_NATURAL_FREQUENCY**2,) * 3
    kd: tuple[float, ...] = (2.0 * DEFAULT_DAMPING_RATIO * DEFAULT_NATURAL_FREQUENCY,) * 3

    @classmethod
    def from_frequency(cls, natural_frequency: float | tuple[float, ...],
                       damping_ratio: float | tuple[float, ...] = DEFAULT_DAMPING_RATIO,
                       dof: int = 3) -> TrackingGains:
        w = np.broadcast_to(np.asarray(natural_frequency, dtype=float), (dof,))
        z = np.broadcast_to(np.asarray(damping_ratio, dtype=float), (dof,))
        return cls(kp=tuple(float(v) for v in w**2), kd=tuple(float(v) for v in 2.0 * z * w))

    @property
    def natural_frequency(self) -> Array:
        return np.sqrt(np.asarray(self.kp, dtype=float))

    @property
    def damping_ratio(self) -> Array:
        return np.asarray(self.kd, dtype=float) / (2.0 * self.natural_frequency)


@dataclass(frozen=True)
class TorqueCommand:
    """The torque to apply, what it was before clipping, and which joints were clipped / clamped."""

    tau: Array
    tau_unclipped: Array
    saturated: Array
    reference_clamped: Array


class ArmModel(Protocol):
    """What the controller needs of an arm's dynamics (ArmDynamics, SerialChainDynamics)."""

    def inverse_dynamics(self, q: Array, qd: Array, qdd: Array) -> Array: ...

    def gravity_torque(self, q: Array) -> Array: ...

    def mass_matrix(self, q: Array) -> Array: ...


class Limits(Protocol):
    """Joint position range (rad) and torque limits (N m), one per actuated joint (a datasheet's
    JointLimits, a WallArm)."""

    position_min: Array
    position_max: Array
    torque_max: Array


@dataclass
class ComputedTorqueController:
    """tau(q, qd, reference): computed torque, or PD + gravity with ``pd_only``.

    ``model`` and ``joints`` default to the packaged Buehgler datasheet; ``nominal_pose`` is where
    pd_only's torque gains are matched (default the Buehgler's paddle-level pose). ``coulomb``
    (N m per joint, default none) is compensated at the reference velocity plus
    ``coulomb_error_rate`` (1/s) times the position error, smoothed over ``coulomb_smoothing``
    (rad/s), in computed-torque mode.
    """

    model: ArmModel | None = None
    joints: Limits | None = None
    gains: TrackingGains = field(default_factory=TrackingGains)
    pd_only: bool = False
    joint_margin: float = DEFAULT_JOINT_MARGIN
    nominal_pose: Array = field(default_factory=lambda: NOMINAL_POSE.copy())
    coulomb: Array | None = None
    coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING
    coulomb_error_rate: float = DEFAULT_COULOMB_ERROR_RATE

    def __post_init__(self) -> None:
        self.model = ArmDynamics() if self.model is None else self.model
        joints = default_datasheet().joints if self.joints is None else self.joints
        self.q_min = np.asarray(joints.position_min) + self.joint_margin
        self.q_max = np.asarray(joints.position_max) - self.joint_margin
        self.tau_max = np.asarray(joints.torque_max)
        self.kp = np.asarray(self.gains.kp, dtype=float)
        self.kd = np.asarray(self.gains.kd, dtype=float)
        dof = len(self.q_min)
        self.fc = np.zeros(dof) if self.coulomb is None else np.asarray(self.coulomb, dtype=float)
        for name, v in (('kp', self.kp), ('kd', self.kd), ('torque_max', self.tau_max),
                        ('nominal_pose', np.asarray(self.nominal_pose)), ('coulomb', self.fc)):
            if v.shape != (dof,):
                raise ValueError(f'{name} needs {dof} values (one per actuated joint), '
                                 f'got {v.tolist()}')
        m_nominal = np.diag(self.model.mass_matrix(self.nominal_pose))
        self.pd_kp = m_nominal * self.kp
        self.pd_kd = m_nominal * self.kd

    def clamp_reference(
        self, q_ref: Array, qd_ref: Array, qdd_ref: Array
    ) -> tuple[Array, Array, Array, Array]:
        """Reference kept inside the joint range less the margin; clamped joints get zero qd,
        qdd."""
        q_ref = np.asarray(q_ref, dtype=float)
        clamped = (q_ref < self.q_min) | (q_ref > self.q_max)
        q_c = np.clip(q_ref, self.q_min, self.q_max)
        qd_c = np.where(clamped, 0.0, np.asarray(qd_ref, dtype=float))
        qdd_c = np.where(clamped, 0.0, np.asarray(qdd_ref, dtype=float))
        return q_c, qd_c, qdd_c, clamped

    def command(self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array,
                pd_only: bool | None = None) -> TorqueCommand:
        """Joint torques for measured (q, qd) and reference (q_ref, qd_ref, qdd_ref).

        ``pd_only`` overrides the controller's mode for this call.
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        q_ref, qd_ref, qdd_ref, clamped = self.clamp_reference(q_ref, qd_ref, qdd_ref)
        e, ed = q_ref - q, qd_ref - qd
        if self.pd_only if pd_only is None else pd_only:
            tau = self.pd_kp * e + self.pd_kd * ed + self.model.gravity_torque(q)
        else:
            # M(q) acc + C qd + g + D qd in one recursive Newton-Euler pass (half the cost of
            # building M and the bias separately).
            tau = self.model.inverse_dynamics(q, qd, qdd_ref + self.kp * e + self.kd * ed)
            if self.fc.any():
                tau = tau + coulomb_compensation(self.fc, qd_ref, e, self.coulomb_smoothing,
                                                 self.coulomb_error_rate)
        clipped = np.clip(tau, -self.tau_max, self.tau_max)
        return TorqueCommand(
            tau=clipped, tau_unclipped=tau, saturated=clipped != tau, reference_clamped=clamped
        )

    def torque(self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array,
               pd_only: bool | None = None) -> Array:
        """The clipped torque of :meth:`command` alone."""
        return self.command(q, qd, q_ref, qd_ref, qdd_ref, pd_only).tau

    def hold(self, q: Array, qd: Array, q_hold: Array) -> TorqueCommand:
        """Gravity-compensated hold of q_hold (used before any reference exists)."""
        zero = np.zeros(len(self.q_min))
        return self.command(q, qd, q_hold, zero, zero)


__all__ = [
    'DEFAULT_DAMPING_RATIO',
    'DEFAULT_JOINT_MARGIN',
    'DEFAULT_NATURAL_FREQUENCY',
    'NOMINAL_POSE',
    'ArmModel',
    'ComputedTorqueController',
    'Limits',
    'TorqueCommand',
    'TrackingGains',
]
