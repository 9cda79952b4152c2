"""Free flight of a ball, the one model every package shares (Rizzi & Koditschek 1992, eqs. 1-2).

Plain numpy, no ROS import: the observer's Kalman prediction, the laws' look-ahead, the vision
node's search windows and the bag analysis all use these definitions of gravity and flight.
A ball state is w = (b, bdot) in R^6, world frame (REP-103: z up, gravity along -z).
"""

from __future__ import annotations

import numpy as np

#: gamma of eq. (1), m/s^2: the project's one value of gravity.
GRAVITY = 9.81


def flight_matrices(s: float, gravity: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """(A_s, a_s) of eq. (2): w(t + s) = A_s w(t) + a_s (s may be negative: back-propagation)."""
    a = np.eye(6)
    a[0, 3] = a[1, 4] = a[2, 5] = s
    return a, np.array([0.0, 0.0, -0.5 * gravity * s * s, 0.0, 0.0, -gravity * s])


def predict_ball(w: np.ndarray, dt: float, gravity: float = GRAVITY) -> np.ndarray:
    """Ballistic prediction of eq. (2): the state dt seconds later (dt may be negative), exact."""
    w = np.asarray(w, dtype=float)
    out = w.copy()
    out[:3] += dt * w[3:]
    out[2] -= 0.5 * gravity * dt * dt
    out[5] -= gravity * dt
    return out
