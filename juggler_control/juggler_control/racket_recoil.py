"""Assumption 3 of Nakashima et al. made quantitative: the racket recoils at the hit. No ROS.

Eq. (7) keeps the racket velocity V_R unchanged through the impact. During the (1 ms) contact the
motors' torques are fixed, so the arm reacts to the ball's impulse as a free rigid-body system with
the effective mass of the racket face along its normal n at the contact point c,

    M_eff = 1 / (n^T J_c M(q)^-1 J_c^T n),      J_c the translational Jacobian at c,

(~0.51 kg for the wall arm at its hitting pose: the wrist is light). With the ball mass m and
mu = m / M_eff, momentum and the restitution e *relative to the racket after the hit* give the ball

    v' = v + (1 + e) / (1 + mu) n n.(V_R - v),

i.e. eq. (7) with V_R taken before the hit and the effective coefficient e_eff = (1 + e)/(1 + mu) -
1 (0.830 for e = 0.84). Using e_eff in the law's eqs. (12)-(23) removes a steady ~2 cm overshoot of
the hit point in MuJoCo (and on a real arm, whose racket is as light).
"""

from __future__ import annotations

import numpy as np

from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_description.serial_chain import geometric_jacobian
from juggler_description.wall_arm_kinematics import WallArm, default_wall_arm, racket_frame

Array = np.ndarray


def racket_effective_mass(
    q: Array, arm: WallArm | None = None, dynamics: SerialChainDynamics | None = None
) -> float:
    """M_eff of the racket face centre along the face normal at joint configuration q (kg)."""
    a = default_wall_arm() if arm is None else arm
    dyn = SerialChainDynamics(a.chain) if dynamics is None else dynamics
    r, p = racket_frame(q, a)
    n = r[:, 2]
    j = geometric_jacobian(a.chain, q, p + 0.5 * a.racket_thickness * n)[:3]
    jn = n @ j
    return 1.0 / float(jn @ np.linalg.solve(dyn.mass_matrix(q), jn))


def effective_restitution(e: float, ball_mass: float, racket_mass: float) -> float:
    """e_eff = (1 + e) / (1 + m / M_eff) - 1: eq. (7)'s coefficient when V_R is the racket velocity
    before."""
    return (1.0 + e) / (1.0 + ball_mass / racket_mass) - 1.0


__all__ = ['effective_restitution', 'racket_effective_mass']
