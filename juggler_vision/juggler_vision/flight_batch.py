"""Kalman steps on eq. (2) for a batch of K hypotheses at once (the impact re-fit's candidates).

Rizzi & Koditschek 1992, eq. (2): w_{j+1} = A_s w_j + a_s, A_s = [[I, sI], [0, I]],
a_s = [s^2/2 a''; s a''], b_j = C w_j with C = [I, 0]. An impact re-fit replays the same few
measurements under many (impact time, velocity-jump prior) candidates; each differs only in
when the jump covariance enters. The K candidates go as one (K, 6, 6) array per step: the
cost of 3x3 and 6x6 products is numpy's call overhead, not arithmetic, so a batch costs little
more than one candidate (1 vs 32 candidates side by side: docs/results.md,
``python -m juggler_vision.bench``), which is what keeps the re-fit cheap at 500 Hz.

The block forms below are eq. (2) written out, so no 6x6 A_s is built per candidate:
    P' = A_s P A_s^T + Q(s):  Ppp' = Ppp + s (Ppv + Ppv^T) + s^2 Pvv,  Ppv' = Ppv + s Pvv,
    Pvv' = Pvv, plus Q(s) = q [[s^3/3 I, s^2/2 I], [s^2/2 I, s I]] (see ball_filter.process_noise).
"""

from __future__ import annotations

import math

import numpy as np

from juggler_interfaces.ballistics import GRAVITY, impact_velocity, predict_ball

LOG_2PI = math.log(2.0 * math.pi)
_I3 = np.eye(3)


def predict(x: np.ndarray, p: np.ndarray, s: np.ndarray, q: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (2) over per-candidate intervals s (K,) >= 0: states (K, 6), covariances (K, 6, 6)."""
    x = predict_ball(x, s)
    s33 = s[:, None, None]
    ppp, ppv, pvv = p[:, :3, :3], p[:, :3, 3:], p[:, 3:, 3:]
    out = np.empty_like(p)
    pv_new = ppv + s33 * pvv
    out[:, :3, :3] = (
        ppp + s33 * (ppv + ppv.transpose(0, 2, 1)) + s33 * s33 * pvv + (q / 3.0) * s33**3 * _I3
    )
    out[:, :3, 3:] = pv_new + (q / 2.0) * s33 * s33 * _I3
    out[:, 3:, :3] = out[:, :3, 3:].transpose(0, 2, 1)
    out[:, 3:, 3:] = pvv + q * s33 * _I3
    return x, out


def update(x: np.ndarray, p: np.ndarray, z: np.ndarray, r: np.ndarray,
           b: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measurement update with the position z (3,), covariance r (3, 3), for every candidate;
    b (3, 3): the velocity sensitivity, z = p + b v (None: z = p).

    Returns the updated states, covariances and the log-likelihood (K,) of z under each prediction.
    """
    if b is None:
        s = p[:, :3, :3] + r
        y = z - x[:, :3]
        ph = p[:, :, :3]  # P C^T, (K, 6, 3)
    else:
        h = np.hstack([np.eye(3), b])
        ph = p @ h.T
        s = h @ ph + r
        y = z - x @ h.T
    s_inv = np.linalg.inv(s)
    det = np.linalg.det(s)
    k_gain = ph @ s_inv  # P H^T S^-1, (K, 6, 3)
    sy = np.einsum('kij,kj->ki', s_inv, y)
    nis = np.einsum('ki,ki->k', y, sy)
    x = x + np.einsum('kij,kj->ki', k_gain, y)
    p = p - k_gain @ ph.transpose(0, 2, 1)
    p = 0.5 * (p + p.transpose(0, 2, 1))
    return x, p, -0.5 * (nis + np.log(det) + 3 * LOG_2PI)


def plane_update(x: np.ndarray, p: np.ndarray, n: np.ndarray, target: np.ndarray,
                 var: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scalar measurement n . position = target (K,), variance var, for every candidate.

    The contact anchor of an impact re-fit: at the impact the ball centre is one radius from
    the striking face, whose plane the robot's kinematics give. Returns the updated states,
    covariances and the log-likelihood (K,) of the targets.
    """
    pn = p[:, :, :3] @ n  # P h^T with h = [n, 0], (K, 6)
    s = pn[:, :3] @ n + var  # (K,)
    y = target - x[:, :3] @ n
    x = x + pn * (y / s)[:, None]
    p = p - pn[:, :, None] * pn[:, None, :] / s[:, None, None]
    return x, p, -0.5 * (y * y / s + np.log(s) + LOG_2PI)


def split_update(x_pre: np.ndarray, p_pre: np.ndarray, x_post: np.ndarray, p_post: np.ndarray,
                 cross: np.ndarray, s_l: np.ndarray, s_r: np.ndarray, b_l: np.ndarray,
                 b_r: np.ndarray, z: np.ndarray, r: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A frame whose two exposures straddle the velocity jump, for every candidate (K).

    The left camera saw the flight before the jump at t_l = t_i + s_l (s_l < 0), the right one
    the flight after it at t_r = t_i + s_r (s_r > 0), each by eq. (2) from the state at t_i:
    x_pre = [p; v-] and x_post = [p; v+] (K, 6), covariances p_pre, p_post and cross =
    Cov(x_post, x_pre) (K, 6, 6). To first order the triangulated point is
    z = B_l b(t_l) + B_r b(t_r) (kalman_flight.camera_sensitivities), so the frame is one linear
    measurement of the pair; the update conditions the post-jump state on it (the pre-jump one
    is not needed after the jump). Returns x_post, p_post updated and the log-likelihood (K,).
    """
    k = len(s_l)
    eye = np.broadcast_to(_I3, (k, 3, 3))
    h_l = np.concatenate([eye, s_l[:, None, None] * eye], axis=2)  # (K, 3, 6): b(t_l) from x_pre
    h_r = np.concatenate([eye, s_r[:, None, None] * eye], axis=2)
    h_l, h_r = b_l @ h_l, b_r @ h_r
    g = np.array([0.0, 0.0, -GRAVITY])
    zp = (np.einsum('kij,kj->ki', h_l, x_pre) + np.einsum('kij,kj->ki', h_r, x_post)
          + 0.5 * ((s_l**2)[:, None] * (b_l @ g) + (s_r**2)[:, None] * (b_r @ g)))
    c_hl = cross @ h_l.transpose(0, 2, 1)  # Cov(x_post, b(t_l) part), (K, 6, 3)
    pz = c_hl + p_post @ h_r.transpose(0, 2, 1)  # Cov(x_post, z)
    s = (h_l @ p_pre @ h_l.transpose(0, 2, 1) + h_r @ pz
         + (h_r @ c_hl).transpose(0, 2, 1) + r)
    s = 0.5 * (s + s.transpose(0, 2, 1))
    s_inv = np.linalg.inv(s)
    y = z - zp
    gain = pz @ s_inv
    x = x_post + np.einsum('kij,kj->ki', gain, y)
    p = p_post - gain @ pz.transpose(0, 2, 1)
    p = 0.5 * (p + p.transpose(0, 2, 1))
    nis = np.einsum('ki,kij,kj->k', y, s_inv, y)
    return x, p, -0.5 * (nis + np.log(np.linalg.det(s)) + 3 * LOG_2PI)


def restitution_map(n: np.ndarray, e: float) -> np.ndarray:
    """Eq. (3)'s Jacobian M = I - (1 + e) n n^T (3x3): impact_velocity's image of the unit
    velocities against a still face."""
    return impact_velocity(_I3, np.zeros(3), np.asarray(n, dtype=float), e).T


def restitution_jump(x: np.ndarray, p: np.ndarray, n: np.ndarray, e: float, u_n: float,
                     var: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (3) applied to the pre-impact state of every candidate (K, 6) / (K, 6, 6).

    Rizzi & Koditschek 1992, eq. (3): v+ = v- + (1 + e) n n^T (u - v-), with the face's velocity
    u = u_n n: the one definition, ballistics.impact_velocity, on the (K, 3) velocities at once.
    Eq. (3) is linear in v-, with Jacobian M = I - (1 + e) n n^T, which is impact_velocity's
    image of the unit velocities against a still face; the pre-impact velocity's covariance
    goes through M (a well-fitted v- gives a well-known v_n+), and var, the stated uncertainty
    of the law itself (restitution, the face's speed), is added along n. The position is
    continuous and untouched.
    """
    n = np.asarray(n, dtype=float)
    m = restitution_map(n, e)
    x = x.copy()
    x[:, 3:] = impact_velocity(x[:, 3:], u_n * n, n, e)
    p = p.copy()
    p[:, :3, 3:] = p[:, :3, 3:] @ m.T
    p[:, 3:, :3] = p[:, :3, 3:].transpose(0, 2, 1)
    p[:, 3:, 3:] = m @ p[:, 3:, 3:] @ m.T + var * np.outer(n, n)
    return x, p
