"""Task-space linearising compensator of the wall arm (Nakashima et al., eqs. 4 and 8-10). No ROS.

Eq. (8): tau = J_R^T (M_R u_R + C_R xdot_R + N_R), with the task-space model of eq. (4)

    M_R = J^-T M J^-1,   C_R xdot_R = J^-T (C qd - M J^-1 Jdot qd),   N_R = J^-T N

(using d/dt J^-1 = -J^-1 Jdot J^-1), which is the same torque as

    tau = M J_R^-1 (u_R - Jdot_R qd) + C qd + N          (computed this way: no explicit inverses)

and turns eq. (4) into xdd_R = u_R (eqs. 9-10). The new input is a PD on the racket pose:
u_R = xdd_d + Kp (x_d - x_R) + Kd (xd_d - xd_R), the angle errors wrapped. The datasheet's viscous
joint friction D qd is compensated too (eq. 1 has none; the simulated arm does), and so is the
datasheet's Coulomb friction Fc (identified by ``juggler calibrate arm``), as the joint controller
does it: Fc tanh((qd_d + lambda e_q) / v_s) at the reference's joint velocity qd_d = J_R^-1 xd_d
and the pose error in joint space e_q = J_R^-1 (x_d - x_R) (``coulomb_friction``). Torques clip
at the datasheet limits.

Cost (issue 11): the command runs at 500 Hz, so the racket's pose, J_R and Jdot_R qd come from
one plain-float forward-kinematics pass (``racket_motion``) whose frames the plain-float inverse
dynamics (``FloatChainDynamics``) reuses. ``float_path=False`` builds the same controller on the
numpy models (``racket_motion_numpy``, ``SerialChainDynamics``): the reference a test pins it to
and ``juggler_control.bench`` times it against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from juggler_control.coulomb_friction import (
    DEFAULT_COULOMB_ERROR_RATE,
    DEFAULT_COULOMB_SMOOTHING,
    coulomb_compensation,
)
from juggler_control.serial_chain_dynamics import FloatChainDynamics, SerialChainDynamics
from juggler_description.wall_arm_kinematics import (
    RacketMotion,
    WallArm,
    default_wall_arm,
    pose_error,
    racket_motion,
    racket_motion_numpy,
)

Array = np.ndarray


def _gains(omega: float, zeta: float = 1.0) -> tuple[Array, Array]:
    return np.full(5, omega**2), np.full(5, 2.0 * zeta * omega)


@dataclass(frozen=True)
class TaskSpaceGains:
    """Kp (1/s^2) and Kd (1/s) per racket coordinate [x, y, z, theta_Rx, theta_Ry]: by default
    critically damped at 25 rad/s (settles in ~0.2 s, well inside one flight of ~0.6 s)."""

    kp: Array = field(default_factory=lambda: _gains(25.0)[0])
    kd: Array = field(default_factory=lambda: _gains(25.0)[1])


def wall_arm_dynamics(arm: WallArm | None = None, float_path: bool = True
                      ) -> SerialChainDynamics:
    """Eq. (1) for the wall arm: the datasheet's chain (racket included) and joint friction (RNEA
    in plain floats unless ``float_path`` is False)."""
    a = default_wall_arm() if arm is None else arm
    return (FloatChainDynamics if float_path else SerialChainDynamics)(a.chain, a.damping)


class TaskSpaceController:
    """Eqs. (8)-(10): racket-pose reference (x_d, xd_d, xdd_d) and joint state in, joint torques
    out."""

    def __init__(self, arm: WallArm | None = None, gains: TaskSpaceGains | None = None,
                 coulomb_smoothing: float = DEFAULT_COULOMB_SMOOTHING,
                 coulomb_error_rate: float = DEFAULT_COULOMB_ERROR_RATE,
                 float_path: bool = True) -> None:
        self.arm = default_wall_arm() if arm is None else arm
        self.gains = TaskSpaceGains() if gains is None else gains
        self.coulomb_smoothing = coulomb_smoothing
        self.coulomb_error_rate = coulomb_error_rate
        self.dynamics = wall_arm_dynamics(self.arm, float_path)
        self._motion = racket_motion if float_path else racket_motion_numpy

    def motion(self, q: Array, qd: Array) -> RacketMotion:
        """x_R, J_R and Jdot_R qd at (q, qd), from this controller's kinematics."""
        return self._motion(q, qd, self.arm)

    def pd_input(self, x_d: Array, xd_d: Array, xdd_d: Array, x: Array, xd: Array) -> Array:
        """u_R of eqs. (9)-(10): feedforward acceleration plus PD on the pose error."""
        return (np.asarray(xdd_d, float) + self.gains.kp * pose_error(x_d, x)
                + self.gains.kd * (np.asarray(xd_d, float) - np.asarray(xd, float)))

    def compensator(self, q: Array, qd: Array, u: Array,
                    motion: RacketMotion | None = None) -> Array:
        """Eq. (8), unclipped: tau = M J^-1 (u - Jdot qd) + C qd + N (+ D qd); ``motion`` is
        ``self.motion(q, qd)`` if the caller has it."""
        m = self.motion(q, qd) if motion is None else motion
        qdd = np.linalg.solve(m.jacobian, np.asarray(u, float) - m.jdot_qd)
        return self.dynamics.inverse_dynamics(q, qd, qdd)

    def torque(self, q: Array, qd: Array, x_d: Array, xd_d: Array, xdd_d: Array) -> Array:
        """The clipped joint torques that make the racket track the reference."""
        m = self.motion(q, qd)
        xd = m.jacobian @ np.asarray(qd, float)
        tau = self.compensator(q, qd, self.pd_input(x_d, xd_d, xdd_d, m.x, xd), m)
        if self.arm.coulomb.any():
            # the reference joint velocity and the pose error, both through J^-1 (small errors)
            qd_d = np.linalg.solve(m.jacobian, np.asarray(xd_d, float))
            e_q = np.linalg.solve(m.jacobian, pose_error(x_d, m.x))
            tau = tau + coulomb_compensation(self.arm.coulomb, qd_d, e_q, self.coulomb_smoothing,
                                             self.coulomb_error_rate)
        return np.clip(tau, -self.arm.torque_max, self.arm.torque_max)

    def task_space_model(self, q: Array, qd: Array) -> tuple[Array, Array, Array]:
        """(M_R, C_R xdot_R, N_R) of eq. (4), for checks and analysis (friction excluded)."""
        motion = self.motion(q, qd)
        j, jdqd = motion.jacobian, motion.jdot_qd
        j_inv = np.linalg.inv(j)
        m = self.dynamics.mass_matrix(q)
        return (j_inv.T @ m @ j_inv, j_inv.T @ (self.dynamics.coriolis(q, qd) - m @ j_inv @ jdqd),
                j_inv.T @ self.dynamics.gravity_torque(q))


__all__ = ['TaskSpaceController', 'TaskSpaceGains', 'wall_arm_dynamics']
