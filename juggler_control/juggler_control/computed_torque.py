"""Joint torque controller: computed torque (inverse dynamics + PD) on the arm model. No ROS imports.

Section 2.4 of Rizzi & Koditschek 1992: the one-juggle worked with decoupled PD around the mirror-law
trajectory; the two-juggle needed "an inverse dynamics scheme that matches exactly our model of the
robot's Lagrangian dynamics". Both are here:

    computed torque:  tau = M(q) (qdd_ref + Kp (q_ref - q) + Kd (qd_ref - qd)) + C(q, qd) qd + g(q) + D qd
    pd_only:          tau = Kp_t (q_ref - q) + Kd_t (qd_ref - qd) + g(q)

With an exact model, computed torque makes every joint's error obey e'' + Kd e' + Kp e = 0 (decoupled,
independent of the configuration). pd_only keeps gravity compensation (only g(q), the best-known part
of the model: without it the paddle rod sags by g/Kp) and uses fixed torque gains Kp_t = m_jj Kp,
Kd_t = m_jj Kd with m_jj the diagonal of M at the nominal pose (paddle level, q = (0, -pi/2, 0)), so
both modes have the same bandwidth there.

Reference safety: q_ref is clamped into [min + margin, max - margin] of the datasheet's joint range; on
a clamped joint qd_ref and qdd_ref are zeroed, so the reference is a consistent "stop at the margin"
rather than a position that is held while its velocity still points into the limit. The final torque is
clipped to the datasheet's motor limits (flags tell the caller what happened).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.buehgler_kinematics import ArmDatasheet, default_datasheet

Array = np.ndarray

#: The paddle-level pose at which pd_only's torque gains are matched to the computed-torque gains.
NOMINAL_POSE = np.array([0.0, -0.5 * math.pi, 0.0])


@dataclass(frozen=True)
class TorqueGains:
    """Error-dynamics gains. Defaults: natural frequency 40 rad/s (settling ~0.1 s, well inside the
    ~0.3 s a ball falls from its apex, yet far below the 500 Hz control rate), critically damped.

    natural_frequency (rad/s) and damping_ratio are per joint; Kp = w^2 (1/s^2), Kd = 2 zeta w (1/s).
    joint_margin (rad): the reference is kept this far inside the joint range.
    """

    natural_frequency: tuple[float, float, float] = (40.0, 40.0, 40.0)
    damping_ratio: tuple[float, float, float] = (1.0, 1.0, 1.0)
    joint_margin: float = 0.05

    @property
    def kp(self) -> Array:
        return np.asarray(self.natural_frequency) ** 2

    @property
    def kd(self) -> Array:
        return 2.0 * np.asarray(self.damping_ratio) * np.asarray(self.natural_frequency)


@dataclass(frozen=True)
class TorqueCommand:
    """The torque to apply, what it was before clipping, and which joints were clipped / clamped."""

    tau: Array
    tau_unclipped: Array
    saturated: Array
    reference_clamped: Array


@dataclass
class ComputedTorqueController:
    """tau(q, qd, reference): computed torque, or PD + gravity with ``pd_only``."""

    gains: TorqueGains = field(default_factory=TorqueGains)
    pd_only: bool = False
    datasheet: ArmDatasheet | None = None
    model: ArmDynamics | None = None

    def __post_init__(self) -> None:
        ds = default_datasheet() if self.datasheet is None else self.datasheet
        self.model = ArmDynamics(ds) if self.model is None else self.model
        self.q_min = np.asarray(ds.joints.position_min) + self.gains.joint_margin
        self.q_max = np.asarray(ds.joints.position_max) - self.gains.joint_margin
        self.tau_max = np.asarray(ds.joints.torque_max)
        m_nominal = np.diag(self.model.mass_matrix(NOMINAL_POSE))
        self.pd_kp = m_nominal * self.gains.kp
        self.pd_kd = m_nominal * self.gains.kd

    def clamp_reference(self, q_ref: Array, qd_ref: Array, qdd_ref: Array) -> tuple[Array, Array, Array, Array]:
        """Reference kept inside the joint range less the margin; clamped joints get zero qd, qdd."""
        q_ref = np.asarray(q_ref, dtype=float)
        clamped = (q_ref < self.q_min) | (q_ref > self.q_max)
        q_c = np.clip(q_ref, self.q_min, self.q_max)
        qd_c = np.where(clamped, 0.0, np.asarray(qd_ref, dtype=float))
        qdd_c = np.where(clamped, 0.0, np.asarray(qdd_ref, dtype=float))
        return q_c, qd_c, qdd_c, clamped

    def command(self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array) -> TorqueCommand:
        """Joint torques for measured (q, qd) and reference (q_ref, qd_ref, qdd_ref)."""
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        q_ref, qd_ref, qdd_ref, clamped = self.clamp_reference(q_ref, qd_ref, qdd_ref)
        e, ed = q_ref - q, qd_ref - qd
        if self.pd_only:
            tau = self.pd_kp * e + self.pd_kd * ed + self.model.gravity_torque(q)
        else:
            acc = qdd_ref + self.gains.kp * e + self.gains.kd * ed
            tau = self.model.mass_matrix(q) @ acc + self.model.bias(q, qd)
        clipped = np.clip(tau, -self.tau_max, self.tau_max)
        return TorqueCommand(tau=clipped, tau_unclipped=tau, saturated=clipped != tau, reference_clamped=clamped)

    def hold(self, q: Array, qd: Array, q_hold: Array) -> TorqueCommand:
        """Gravity-compensated hold of q_hold (used before any reference exists)."""
        zero = np.zeros(3)
        return self.command(q, qd, q_hold, zero, zero)


__all__ = ['NOMINAL_POSE', 'ComputedTorqueController', 'TorqueCommand', 'TorqueGains']
