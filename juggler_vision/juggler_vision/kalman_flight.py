"""Kalman steps on eq. (2) for one ball state (the batched candidates: flight_batch).

Rizzi & Koditschek 1992, eq. (2): w_{j+1} = A_s w_j + a_s with b_j = C w_j, C = [I, 0]; white
acceleration noise of density q gives the process noise of `process_noise`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from juggler_interfaces.ballistics import GRAVITY
from juggler_interfaces.ballistics import flight_matrices as flight_transition

from .triangulation import inv3 as _inv3

ACCEL = np.array([0.0, 0.0, -GRAVITY])
LOG_2PI = math.log(2.0 * math.pi)


_I3 = np.eye(3)
# process_noise = q (s^3/3 Q3 + s^2/2 Q2 + s Q1): constant patterns, so no np.block per call.
_Q3 = np.kron(np.array([[1.0, 0.0], [0.0, 0.0]]), _I3)
_Q2 = np.kron(np.array([[0.0, 1.0], [1.0, 0.0]]), _I3)
_Q1 = np.kron(np.array([[0.0, 0.0], [0.0, 1.0]]), _I3)


def process_noise(s: float | np.ndarray, q: float) -> np.ndarray:
    """Covariance gained over |s| from white acceleration noise of density q (m^2/s^3).

    Discretisation of eq. (1) with b'' = a'' + w, E[w w^T] = q I delta(t):
    Q = q [[s^3/3 I, s^2/2 I], [s^2/2 I, s I]]. Intervals s of shape (K, 1, 1): (K, 6, 6).
    """
    s = abs(s)
    return (q * s**3 / 3.0) * _Q3 + (q * s * s / 2.0) * _Q2 + (q * s) * _Q1


def flight_transitions(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (2)'s (A_s, a_s) for each interval of s (K,): (K, 6, 6) and (K, 6), the numbers of
    `flight_transition` (ballistics.flight_matrices) one s at a time."""
    k = len(s)
    a = np.zeros((k, 36))  # flat rows: the diagonal and the three s entries are strided sets
    a[:, ::7] = 1.0
    a[:, 3] = a[:, 10] = a[:, 17] = s  # A[0, 3], A[1, 4], A[2, 5]
    a = a.reshape(k, 6, 6)
    b = np.zeros((k, 6))
    b[:, 2] = -0.5 * GRAVITY * s * s
    b[:, 5] = -GRAVITY * s
    return a, b


def carry_many(x: np.ndarray, p: np.ndarray, s: np.ndarray, q: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """One state x (6,), covariance p (6, 6) carried by eq. (2) over each interval of s (K,),
    with the process noise: (K, 6), (K, 6, 6). Each row has the numbers of the one-interval
    step (``A x + a``, ``A P A^T + Q``: numpy's stacked products run the same kernels), so a
    burst of ticks costs one call instead of one per tick."""
    a, b = flight_transitions(s)
    return a @ x + b, a @ p @ a.transpose(0, 2, 1) + process_noise(s[:, None, None], q)


@dataclass
class Record:
    """A measurement and the filter state (at its own time) just before it was applied."""

    t: float
    z: np.ndarray
    r: np.ndarray
    x_before: np.ndarray
    p_before: np.ndarray
    t_before: float
    b: np.ndarray | None = None  # velocity sensitivity: z = p + b v (None: z = p)
    # The two cameras' exposure times (left, right; None: both at t). A velocity jump between
    # them splits the frame: one camera saw the flight before it, the other after.
    exposures: tuple[float, float] | None = None

    @property
    def t_last(self) -> float:
        """The later exposure: a jump before it reaches at least one of the two images."""
        return self.t if self.exposures is None else max(self.t, *self.exposures)


def camera_sensitivities(rec: Record) -> tuple[np.ndarray, np.ndarray]:
    """(B_l, B_r), 3x3 each: the triangulated point is B_l x(t_l) + B_r x(t_r) to first order.

    With dt = t_cam - t, triangulation.velocity_sensitivity's B is dt_l B_l + dt_r B_r and
    B_l + B_r = I (both are (J^T J)^-1 J^T D_cam J, D_cam selecting one camera's rows), so B
    and the two offsets give both: B_r = (B - dt_l I) / (dt_r - dt_l).
    """
    if rec.exposures is None or rec.b is None or rec.exposures[0] == rec.exposures[1]:
        raise ValueError('a split frame needs two different exposure times and its B')
    dt_l, dt_r = rec.exposures[0] - rec.t, rec.exposures[1] - rec.t
    b_r = (rec.b - dt_l * _I3) / (dt_r - dt_l)
    return _I3 - b_r, b_r


def kf_step(
    x: np.ndarray, p: np.ndarray, t: float, t_new: float, z: np.ndarray, r: np.ndarray, q: float,
    b: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Predict by eq. (2) to t_new and update with position z (covariance r).

    b: the measurement's velocity sensitivity (cameras exposed at different times): then
    z = p + b v, H = [I, b] instead of C = [I, 0].
    Returns the updated state, covariance and the log-likelihood of z under the prediction.
    """
    a, tb = flight_transition(t_new - t)
    x = a @ x + tb
    p = a @ p @ a.T + process_noise(t_new - t, q)
    if b is None:
        y = z - x[:3]
        ph = p[:, :3]  # P C^T
        s_inv, s_det = _inv3(p[:3, :3] + r)
    else:
        h = np.hstack([_I3, b])
        y = z - h @ x
        ph = p @ h.T
        s_inv, s_det = _inv3(h @ ph + r)
    k_gain = ph @ s_inv  # P H^T S^-1
    nis = float(y @ s_inv @ y)
    x = x + k_gain @ y
    p = p - k_gain @ ph.T
    p = 0.5 * (p + p.T)
    loglik = -0.5 * (nis + math.log(s_det) + 3 * LOG_2PI)
    return x, p, loglik


__all__ = ['ACCEL', 'LOG_2PI', 'Record', 'camera_sensitivities', 'carry_many', 'flight_transition',
           'flight_transitions', 'kf_step', 'process_noise']
