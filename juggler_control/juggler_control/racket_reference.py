"""Racket-pose references <-> joint references of the wall arm (Nakashima et al., eqs. 2-3). No ROS.

The topic contract carries joint references (q, qd, qdd). The wall law thinks in racket poses
x_R = [p_R; theta_Rx; theta_Ry] (eq. 2) and the task-space controller (eq. 8) tracks racket poses,
so the two conversions live here, once:

    pose -> joint (the law):       q = h^-1(x_d) (IK, warm-started),  qd = J_R^-1 xd_d,
                                   qdd = J_R^-1 (xdd_d - Jdot_R qd)                       (eq. 3 and
                                   its
    joint -> pose (the controller): x_d = h(q),  xd_d = J_R qd,  xdd_d = J_R qdd + Jdot_R qd
    derivative)

The round trip is the identity (a test checks it to 1e-9).

Both run at the control rate, so both take their kinematics from the plain-float pass
(``racket_motion``, ``solve_ik``; issue 11): pose, J_R and the exact Jdot_R qd. ``float_path=False``
gives the numpy formulation (``racket_pose`` / ``racket_jacobian`` in the IK, Jdot_R qd by a
central difference of J_R), the reference a test pins the float path to.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from juggler_description.wall_arm_kinematics import (
    RacketMotion,
    WallArm,
    default_wall_arm,
    inverse_kinematics,
    racket_jacobian,
    racket_jacobian_dot_qd,
    racket_jacobian_dot_qd_exact,
    racket_motion,
    solve_ik,
)

Array = np.ndarray


@dataclass(frozen=True)
class PoseReference:
    """Racket pose x_R (eq. 3: [p_R (m); theta_Rx, theta_Ry (rad)]) with its first two
    derivatives."""

    x: Array
    xd: Array
    xdd: Array


@dataclass(frozen=True)
class JointReference:
    """Joint positions (rad), rates (rad/s), accelerations (rad/s^2) of the five active joints."""

    q: Array
    qd: Array
    qdd: Array


def joint_reference(pose: PoseReference, q_seed: Array, arm: WallArm | None = None,
                    ik_tol: float = 1e-10, float_path: bool = True) -> JointReference:
    """Eq. (3) inverted: IK from ``q_seed`` (raises ValueError if it fails), then
    qd = J_R^-1 xd, qdd = J_R^-1 (xdd - Jdot_R qd)."""
    a = default_wall_arm() if arm is None else arm
    if float_path:
        q, j = solve_ik(pose.x, q_seed, a, tol=ik_tol)
        qd = np.linalg.solve(j, np.asarray(pose.xd, float))
        jdot_qd = racket_jacobian_dot_qd_exact(q, qd, a)
    else:
        q = inverse_kinematics(pose.x, q_seed, a, tol=ik_tol, float_path=False)
        j = racket_jacobian(q, a)
        qd = np.linalg.solve(j, np.asarray(pose.xd, float))
        jdot_qd = racket_jacobian_dot_qd(q, qd, a)
    qdd = np.linalg.solve(j, np.asarray(pose.xdd, float) - jdot_qd)
    return JointReference(q, qd, qdd)


def pose_reference(ref: JointReference, arm: WallArm | None = None,
                   motion: Callable[[Array, Array, WallArm], RacketMotion] = racket_motion
                   ) -> PoseReference:
    """Eq. (2)-(3) forward: x_d = h(q), xd_d = J_R qd, xdd_d = J_R qdd + Jdot_R qd (from one
    ``motion`` pass: the plain-float ``racket_motion`` unless told otherwise)."""
    m = motion(ref.q, ref.qd, default_wall_arm() if arm is None else arm)
    return PoseReference(m.x, m.jacobian @ ref.qd, m.jacobian @ ref.qdd + m.jdot_qd)


__all__ = ['JointReference', 'PoseReference', 'joint_reference', 'pose_reference']
