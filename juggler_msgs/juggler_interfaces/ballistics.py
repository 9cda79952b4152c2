"""Free flight and impact of a ball, the models every package shares (Rizzi & Koditschek 1992,
eqs. 1-3).

Plain numpy, no ROS import: the observer's Kalman prediction, the laws' look-ahead, the vision
node's search windows and the bag analysis all use these definitions of gravity and flight.
A ball state is w = (b, bdot) in R^6, world frame (REP-103: z up, gravity along -z).
"""

from __future__ import annotations

import math

import numpy as np

#: gamma of eq. (1), m/s^2: the project's one value of gravity.
GRAVITY = 9.81


def flight_matrices(s: float, gravity: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """(A_s, a_s) of eq. (2): w(t + s) = A_s w(t) + a_s (s may be negative: back-propagation)."""
    a = np.eye(6)
    a[0, 3] = a[1, 4] = a[2, 5] = s
    return a, np.array([0.0, 0.0, -0.5 * gravity * s * s, 0.0, 0.0, -gravity * s])


def predict_ball(w: np.ndarray, dt: float | np.ndarray, gravity: float = GRAVITY) -> np.ndarray:
    """Ballistic prediction of eq. (2): the state dt seconds later (dt may be negative), exact.

    ``w`` may be a batch (K, 6) with one interval each in ``dt`` (K,).
    """
    w = np.asarray(w, dtype=float)
    out = w.copy()
    out[..., :3] += np.expand_dims(dt, -1) * w[..., 3:]
    out[..., 2] -= 0.5 * gravity * dt * dt
    out[..., 5] -= gravity * dt
    return out


def apex_time(vz: float, gravity: float = GRAVITY) -> float:
    """Time (s) from a state with vertical velocity vz (m/s) to its flight's apex, eq. (2).

    Negative for a falling ball: the apex it had already passed.
    """
    return vz / gravity


def fall_time(z: float, vz: float, height: float, gravity: float = GRAVITY) -> float | None:
    """Time (s) until a flight at height z (m) with vertical velocity vz falls through ``height``.

    The later root of eq. (2)'s z(s) = height: z + vz s - gravity s^2 / 2 = height. None if the
    flight's apex is below ``height`` (it never gets there).
    """
    disc = vz ** 2 + 2.0 * gravity * (z - height)
    if disc < 0.0:
        return None
    return (vz + math.sqrt(disc)) / gravity


def apex_height(z: float, vz: float, gravity: float = GRAVITY) -> float:
    """Height of the apex of a flight that passes height z (m) with vertical velocity vz (m/s).

    Eq. (2) at the time vz / gravity when the vertical velocity vanishes: z + vz^2 / (2 gravity).
    For a falling ball (vz < 0) it is the apex the flight had already passed.
    """
    return float(z) + float(vz) ** 2 / (2.0 * gravity)


def impact_velocity(bdot: np.ndarray, v: np.ndarray, n: np.ndarray, alpha: float) -> np.ndarray:
    """Eq. (3): ball velocity after impact, bdot' = bdot + (1 + alpha) n n^T (v - bdot).

    Tangential velocity is kept and the normal relative velocity reverses scaled by alpha; the
    striker's velocity v at the contact point is unchanged by the impact (striker much heavier
    than the ball). ``bdot`` and ``v`` may be batches (K, 3) of one normal n (3,).
    """
    n = np.asarray(n, dtype=float)
    bdot = np.asarray(bdot, dtype=float)
    relative_normal = (np.asarray(v, dtype=float) - bdot) @ n
    return bdot + (1.0 + alpha) * n * np.expand_dims(relative_normal, -1)
