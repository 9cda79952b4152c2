"""Ball flight and impact models (Rizzi & Koditschek 1992, eqs. 1-3, 8, 9). No ROS imports.

A ball state is w = (b, bdot) in R^6 (position of the ball centre, velocity), world frame, z up.
"""

from __future__ import annotations

import numpy as np

from juggler_description.buehgler_kinematics import (
    BuehglerGeometry,
    hit_point_jacobian,
    paddle_normal,
)

# Gravity, the free-flight map of eqs. (1)-(2) and the impact map of eq. (3) are shared by every
# package (re-exported here).
from juggler_interfaces.ballistics import (  # noqa: F401
    GRAVITY,
    flight_matrices,
    impact_velocity,
    predict_ball,
)

Array = np.ndarray


#: The gravity acceleration vector a-double-dot of eq. (1).
GRAVITY_VECTOR = np.array([0.0, 0.0, -GRAVITY])


def collision_map(bdot: Array, q: Array, qd: Array, s2: float, alpha: float,
                  geom: BuehglerGeometry | None = None) -> Array:
    """c(b, bdot, q, qd) of eq. (8): the velocity change of an impact at paddle point s2 (s1 = 0).

    c = -(1 + alpha) n n^T (bdot - D_p Pi_Q qd), with D_p Pi_Q qd the hit-point velocity of eq. (7).
    """
    n = paddle_normal(q)
    v = hit_point_jacobian(q, s2, geom) @ np.asarray(qd, dtype=float)
    return -(1.0 + alpha) * n * float(n @ (np.asarray(bdot, dtype=float) - v))


def environmental_control_system(w: Array, c: Array, t: float, gravity: float = GRAVITY) -> Array:
    """Eq. (9): w_{j+1} = A_t w_j + a_t + [t c; c], impact at w_j followed by a flight of t seconds.

    ``c`` is the impact's velocity change (eq. 8, e.g. from :func:`collision_map`).
    """
    a, a_t = flight_matrices(t, gravity)
    c = np.asarray(c, dtype=float)
    return a @ np.asarray(w, dtype=float) + a_t + np.concatenate([t * c, c])


def vertical_energy(w: Array, gravity: float = GRAVITY) -> float:
    """eta of eq. (13): gamma b_z + 1/2 bdot_z^2 (the printed x subscripts are z), per unit mass."""
    return gravity * float(w[2]) + 0.5 * float(w[5]) ** 2


def time_to_apex(w: Array, gravity: float = GRAVITY) -> float:
    """Flight time until the vertical velocity vanishes (negative if the ball is already
    falling)."""
    return float(w[5]) / gravity


__all__ = [
    'GRAVITY',
    'GRAVITY_VECTOR',
    'collision_map',
    'environmental_control_system',
    'flight_matrices',
    'impact_velocity',
    'predict_ball',
    'time_to_apex',
    'vertical_energy',
]
