"""Closed loop (11) of the mirror law with an ideal paddle: pure numpy, for tests and gain studies.

The paddle follows q(t) = m(w(t)) exactly (perfect tracking), the ball flies by eq. (2) and bounces
by eq. (3) when its centre reaches the paddle plane lifted by one ball radius (n . (b - p) =
r_ball). The return map is taken on the apex section (bdot_z = 0): state (x, y, z, xdot, ydot).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from juggler_control.impact_model import impact_velocity, predict_ball
from juggler_control.mirror_law import DEFAULT_ALPHA, MirrorLaw
from juggler_description.buehgler_kinematics import (
    paddle_normal,
    point_jacobian,
    rotation,
    shoulder_origin,
)
from juggler_interfaces.ballistics import apex_time

Array = np.ndarray

#: Scan step of the impact search (s): the ball moves ~2 cm per step, far less than the paddle size.
_SCAN_STEP = 5e-3
#: Give up when no impact happens within this time after the apex (the ball was missed).
_MAX_FALL_TIME = 2.0


class BallMissed(RuntimeError):
    """The paddle plane was not reached (or was crossed off the paddle) within the time limit."""


@dataclass(frozen=True)
class Impact:
    """One impact: time, ball state before / after, paddle configuration, contact (s1, s2) on the
    paddle."""

    t: float
    w_before: Array
    w_after: Array
    q: Array
    qd: Array
    s1: float
    s2: float


def plane_distance(law: MirrorLaw, w: Array) -> float:
    """Signed distance of the ball centre above the paddle plane, minus the ball radius."""
    q = law.position(w)
    n = paddle_normal(q)
    return float(n @ (w[:3] - shoulder_origin(q, law.geom))) - law.geom.dg - law.ball_radius


def _refine(law: MirrorLaw, w: Array, t_lo: float, t_hi: float) -> float:
    """Root of the plane distance between t_lo (above) and t_hi (below): Illinois regula falsi,
    1e-13 s."""
    f_lo = plane_distance(law, predict_ball(w, t_lo, law.gravity))
    f_hi = plane_distance(law, predict_ball(w, t_hi, law.gravity))
    side = 0
    for _ in range(100):
        t = t_hi - f_hi * (t_hi - t_lo) / (f_hi - f_lo)
        f = plane_distance(law, predict_ball(w, t, law.gravity))
        if f > 0.0:
            t_lo, f_lo = t, f
            if side == 1:
                f_hi *= 0.5
            side = 1
        else:
            t_hi, f_hi = t, f
            if side == -1:
                f_lo *= 0.5
            side = -1
        if t_hi - t_lo < 1e-13 or f == 0.0:
            break
    return t


def next_impact(
    law: MirrorLaw, w: Array, alpha: float = DEFAULT_ALPHA, check_paddle: bool = True
) -> Impact:
    """Fly the ball from w (searching from its next apex on) to the paddle and apply eq. (3)
    there."""
    t = max(0.0, float(w[5]) / law.gravity)  # the ball rises first: no impact before the apex
    if plane_distance(law, predict_ball(w, t, law.gravity)) <= 0.0:
        raise BallMissed('ball below the paddle plane at its apex')
    t_end = t + _MAX_FALL_TIME
    while True:
        t_next = t + _SCAN_STEP
        if plane_distance(law, predict_ball(w, t_next, law.gravity)) <= 0.0:
            break
        t = t_next
        if t > t_end:
            raise BallMissed('no impact within the time limit')
    t_imp = _refine(law, w, t, t_next)
    w_imp = predict_ball(w, t_imp, law.gravity)
    q, qd, _ = law.reference(w_imp)
    n = paddle_normal(q)
    contact = w_imp[:3] - law.ball_radius * n
    rel = rotation(q).T @ (contact - shoulder_origin(q, law.geom))
    s1, s2 = float(rel[1]), float(rel[2])
    if check_paddle and not (law.geom.paddle_s2_min <= s2 <= law.geom.paddle_s2_max
                             and abs(s1) <= 0.5 * law.geom.paddle_width):
        raise BallMissed(f'contact at s1={s1:.3f}, s2={s2:.3f} m is off the paddle')
    v = point_jacobian(q, contact, law.geom) @ qd
    w_after = np.concatenate([w_imp[:3], impact_velocity(w_imp[3:], v, n, alpha)])
    return Impact(t=t_imp, w_before=w_imp, w_after=w_after, q=q, qd=qd, s1=s1, s2=s2)


def apex_state(w: Array, gravity: float) -> Array:
    """(x, y, z, xdot, ydot) at the apex of the flight through w."""
    a = predict_ball(w, apex_time(float(w[5]), gravity), gravity)
    return np.array([a[0], a[1], a[2], a[3], a[4]])


def apex_to_state(a: Array) -> Array:
    return np.array([a[0], a[1], a[2], a[3], a[4], 0.0])


def apex_return_map(law: MirrorLaw, a: Array, alpha: float = DEFAULT_ALPHA) -> Array:
    """Return map of the closed loop (11) on the apex section: apex state -> next apex state."""
    imp = next_impact(law, apex_to_state(a), alpha)
    return apex_state(imp.w_after, law.gravity)


def simulate_apexes(law: MirrorLaw, a0: Array, bounces: int, alpha: float = DEFAULT_ALPHA) -> Array:
    """Apex states (bounces + 1, 5) of the closed loop starting from apex state a0."""
    out = [np.asarray(a0, dtype=float)]
    for _ in range(bounces):
        out.append(apex_return_map(law, out[-1], alpha))
    return np.array(out)


def fixed_point(law: MirrorLaw) -> Array:
    """The vertical one-juggle of eq. (10) the set point encodes, as an apex state."""
    x, y = law.apex_position
    return np.array([x, y, law.apex_height, 0.0, 0.0])


def return_map_jacobian(law: MirrorLaw, a: Array | None = None, alpha: float = DEFAULT_ALPHA,
                        step: float = 1e-6) -> Array:
    """5x5 Jacobian of the apex return map (central differences), at the fixed point by default."""
    a = fixed_point(law) if a is None else np.asarray(a, dtype=float)
    cols = []
    for e in np.eye(5):
        cols.append(
            (apex_return_map(law, a + step * e, alpha) - apex_return_map(law, a - step * e, alpha))
            / (2 * step)
        )
    return np.column_stack(cols)


def spectral_radius(m: Array) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(m))))


def apex_height_sweep(
    law: MirrorLaw,
    gain: str,
    values: Array,
    transient: int = 30,
    record: int = 8,
    alpha: float = DEFAULT_ALPHA,
    a0: Array | None = None,
) -> list[Array]:
    """Bifurcation data (Fig. 4): for each value of gain ``gain`` (a MirrorLawGains field name), the
    apex heights of ``record`` bounces after ``transient`` ones, from a0 (default: 5 cm above the
    set apex). A lost ball gives an empty array for that value.
    """
    a0 = fixed_point(law) + np.array([0.0, 0.0, 0.05, 0.0, 0.0]) if a0 is None else a0
    result = []
    for value in values:
        swept = MirrorLaw(apex_height=law.apex_height, apex_position=law.apex_position,
                          gains=replace(law.gains, **{gain: float(value)}), geom=law.geom,
                          ball_radius=law.ball_radius, gravity=law.gravity)
        try:
            heights = simulate_apexes(swept, a0, transient + record, alpha)[-record:, 2]
        except BallMissed:
            heights = np.array([])
        result.append(heights)
    return result


__all__ = [
    'BallMissed',
    'Impact',
    'apex_height_sweep',
    'apex_return_map',
    'apex_state',
    'apex_to_state',
    'fixed_point',
    'next_impact',
    'plane_distance',
    'return_map_jacobian',
    'simulate_apexes',
    'spectral_radius',
]
