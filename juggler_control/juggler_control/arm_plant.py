"""A numpy arm to calibrate against: rigid-body dynamics plus viscous and Coulomb friction. No ROS.

    M(q) qdd + C(q, qd) qd + g(q) + D qd + Fc sign(qd) = tau

integrated by semi-implicit Euler in steps of at most ``max_step`` per control period (the torque is
held, as a driver holds it). sign is smoothed to tanh(qd / COULOMB_SMOOTHING)
(``coulomb_friction``): the friction's slope Fc / smoothing over the joint's inertia must stay well
below 1 / step, or the explicit friction oscillates about zero speed. Used by tests and by the
adaptive calibration's comparison runs; the MuJoCo simulator is the other plant.
"""

from __future__ import annotations

import numpy as np

from juggler_control.arm_parameter_file import ArmModel
from juggler_control.coulomb_friction import DEFAULT_COULOMB_SMOOTHING, coulomb_torque
from juggler_control.serial_chain_dynamics import SerialChainDynamics

Array = np.ndarray

#: rad/s: below this speed Coulomb friction ramps (tanh) through zero.
COULOMB_SMOOTHING = DEFAULT_COULOMB_SMOOTHING


class ArmPlant:
    """State (q, qd) of ``model``'s arm; :meth:`step` applies a torque for dt."""

    def __init__(
        self, model: ArmModel, q0: Array, qd0: Array | None = None, max_step: float = 2.5e-4
    ) -> None:
        self.dynamics = SerialChainDynamics(model.dynamics_chain(), model.damping)
        self.coulomb = np.asarray(model.coulomb, dtype=float)
        self.torque_max = np.asarray(model.torque_max, dtype=float)
        self.q = np.asarray(q0, dtype=float).copy()
        self.qd = np.zeros_like(self.q) if qd0 is None else np.asarray(qd0, dtype=float).copy()
        self.max_step = max_step

    def step(self, tau: Array, dt: float) -> tuple[Array, Array]:
        tau = np.clip(np.asarray(tau, dtype=float), -self.torque_max, self.torque_max)
        substeps = max(1, int(np.ceil(dt / self.max_step - 1e-9)))
        h = dt / substeps
        for _ in range(substeps):
            friction = coulomb_torque(self.coulomb, self.qd, COULOMB_SMOOTHING)
            qdd = self.dynamics.forward_dynamics(self.q, self.qd, tau - friction)
            self.qd = self.qd + h * qdd
            self.q = self.q + h * self.qd
        return self.q.copy(), self.qd.copy()


__all__ = ['COULOMB_SMOOTHING', 'ArmPlant']
