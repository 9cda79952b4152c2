"""Joint-space computed torque for any serial chain (the wall arm's 'joint' control space). No ROS.

    tau = M(q) (qdd_ref + Kp (q_ref - q) + Kd (qd_ref - qd)) + C(q, qd) qd + N(q) + D qd

(eq. 1 of Nakashima et al. inverted on the controller's own model, SerialChainDynamics), the same law
as computed_torque.ComputedTorqueController for the Buehgler arm, whose nominal-pose PD fallback is
Buehgler-specific. The reference is kept ``joint_margin`` inside the joint range (a clamped joint gets
zero qd_ref, qdd_ref) and the torque is clipped to the datasheet limits.
"""

from __future__ import annotations

import numpy as np

from juggler_control.serial_chain_dynamics import SerialChainDynamics

Array = np.ndarray


class SerialComputedTorque:
    """tau(q, qd, q_ref, qd_ref, qdd_ref) for a chain with limits (position_min/max, torque_max)."""

    def __init__(self, dynamics: SerialChainDynamics, position_min: Array, position_max: Array,
                 torque_max: Array, kp: Array, kd: Array, joint_margin: float = 0.05) -> None:
        self.dynamics = dynamics
        self.q_min = np.asarray(position_min, float) + joint_margin
        self.q_max = np.asarray(position_max, float) - joint_margin
        self.tau_max = np.asarray(torque_max, float)
        self.kp, self.kd = np.asarray(kp, float), np.asarray(kd, float)
        n = dynamics.chain.dof
        for name, v in (('kp', self.kp), ('kd', self.kd), ('torque_max', self.tau_max)):
            if v.shape != (n,):
                raise ValueError(f'{name} needs {n} values (one per active joint), got {v.tolist()}')

    def torque(self, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array) -> Array:
        q_ref = np.asarray(q_ref, float)
        clamped = (q_ref < self.q_min) | (q_ref > self.q_max)
        q_ref = np.clip(q_ref, self.q_min, self.q_max)
        qd_ref = np.where(clamped, 0.0, np.asarray(qd_ref, float))
        qdd_ref = np.where(clamped, 0.0, np.asarray(qdd_ref, float))
        acc = qdd_ref + self.kp * (q_ref - np.asarray(q, float)) + self.kd * (qd_ref - np.asarray(qd, float))
        tau = self.dynamics.inverse_dynamics(q, qd, acc)
        return np.clip(tau, -self.tau_max, self.tau_max)


__all__ = ['SerialComputedTorque']
