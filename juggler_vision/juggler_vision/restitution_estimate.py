"""The effective coefficient of restitution of each striker from the rig's own data. No ROS imports.

Eq. (3) of Rizzi & Koditschek 1992 (and Nakashima et al.'s e, e_w): the ball's velocity relative to
the striking face, along the face normal n, is reversed and scaled by alpha,

    n . (v_after - v_s) = -alpha n . (v_before - v_s),       v_s: the face's material velocity
    there.

Nothing here reads ground truth. The ball's positions come from the observer (or the triangulated
measurements), the face from forward kinematics of the joint states (``striker_surface``):

1. impacts: the times the ball's centre comes within ``contact_gap`` of a face (centre-to-face
distance
   minus the radius), as local minima of that gap with the ball inside the face's extent;
2. around each, a ballistic parabola (known gravity) is fitted by least squares to the positions in
   each flight segment, leaving out ``margin`` seconds next to the impact, where an observer is busy
   re-converging and the measurements may see the ball on the face;
3. the contact time is where the incoming parabola reaches the face (gap 0), and both parabolas'
   velocities there, with the face's velocity from the joint rates at that time, give alpha.

Each face's estimate is the median over its impacts (robust to a missed or spurious one), with the
spread (median absolute deviation scaled to a standard deviation) and the count.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from juggler_description.striker_surface import Surface
from juggler_interfaces.ballistics import GRAVITY

Array = np.ndarray


@dataclass(frozen=True)
class ImpactEstimate:
    """One impact: time (s), which face, alpha, and the normal relative speeds before and after
    (m/s)."""

    time: float
    surface: str
    restitution: float
    approach_speed: float
    separation_speed: float


@dataclass(frozen=True)
class RestitutionSummary:
    """Per face: the median alpha, its spread (1.4826 MAD) and the number of impacts used."""

    surface: str
    restitution: float
    spread: float
    impacts: int


def fit_parabola(t: Array, p: Array, t0: float) -> tuple[Array, Array]:
    """Position and velocity at t0 of the ballistic flight p(t) = p0 + v0 (t - t0) - g/2 (t - t0)^2
    e_z
    that fits the samples best (linear least squares; needs at least 3 samples)."""
    if len(t) < 3:
        raise ValueError(f'a flight segment needs at least 3 samples, got {len(t)}')
    dt = np.asarray(t, dtype=float) - t0
    target = np.asarray(p, dtype=float).copy()
    target[:, 2] += 0.5 * GRAVITY * dt ** 2
    a = np.column_stack([np.ones_like(dt), dt])
    coef, *_ = np.linalg.lstsq(a, target, rcond=None)
    return coef[0], coef[1]


def _flight(p0: Array, v0: Array, dt: float) -> tuple[Array, Array]:
    g = np.array([0.0, 0.0, -GRAVITY])
    return p0 + v0 * dt + 0.5 * g * dt * dt, v0 + g * dt


class JointTrack:
    """Joint positions and rates against time, linearly interpolated."""

    def __init__(self, t: Array, q: Array, qd: Array) -> None:
        self.t, self.q, self.qd = (np.asarray(a, dtype=float) for a in (t, q, qd))
        if len(self.t) < 2 or np.any(np.diff(self.t) <= 0.0):
            raise ValueError('joint states need at least two samples with increasing stamps')

    def at(self, t: float) -> tuple[Array, Array]:
        q = np.array([np.interp(t, self.t, col) for col in self.q.T])
        qd = np.array([np.interp(t, self.t, col) for col in self.qd.T])
        return q, qd


def face_velocity(surface: Callable[[Array], Surface], q: Array, qd: Array, point: Array,
                  h: float = 1e-6) -> Array:
    """Velocity of the face's material point at ``point``: d/dt of (centre + axes u), u fixed."""
    s = surface(q)
    u = s.axes.T @ (np.asarray(point, dtype=float) - s.point)
    ahead, behind = surface(q + h * qd), surface(q - h * qd)
    return ((ahead.point + ahead.axes @ u) - (behind.point + behind.axes @ u)) / (2.0 * h)


def _gap(s: Surface, b: Array, radius: float) -> float:
    return float(s.normal @ (b - s.point)) - radius


def estimate_impacts(
    t: Array,
    positions: Array,
    joints: JointTrack | None,
    moving: Sequence[tuple[str, Callable[[Array], Surface]]] = (),
    static: Sequence[Surface] = (),
    radius: float = 0.02,
    contact_gap: float = 0.015,
    margin: float = 0.03,
    window: float = 0.15,
    min_samples: int = 5,
) -> list[ImpactEstimate]:
    """Every impact of one ball (positions (N, 3) at times t) on the moving faces and static
    ones."""
    t, positions = np.asarray(t, dtype=float), np.asarray(positions, dtype=float)
    faces: list[tuple[str, Callable[[float], Surface], Callable[[Array], Surface] | None]] = []
    for name, surface in moving:
        if joints is None:
            raise ValueError('moving faces need the joint states')
        faces.append((name, lambda tt, s=surface: s(joints.at(tt)[0]), surface))
    for s in static:
        faces.append((s.name, lambda tt, s=s: s, None))
    candidates: list[
        tuple[float, str, Callable[[float], Surface], Callable[[Array], Surface] | None]
    ] = []
    for name, at, surface in faces:
        gaps = np.array([_gap(at(tk), b, radius) if at(tk).contains(b, radius) else np.inf
                         for tk, b in zip(t, positions)])
        for k in range(1, len(t) - 1):
            if gaps[k] <= contact_gap and gaps[k] <= gaps[k - 1] and gaps[k] < gaps[k + 1]:
                candidates.append((float(t[k]), name, at, surface))
    candidates.sort(key=lambda c: c[0])
    out = []
    times = [c[0] for c in candidates]
    for i, (tk, name, at, surface) in enumerate(candidates):
        lo = max(tk - window, times[i - 1] + margin if i > 0 else -np.inf)
        hi = min(tk + window, times[i + 1] - margin if i + 1 < len(times) else np.inf)
        before = (t >= lo) & (t <= tk - margin)
        after = (t >= tk + margin) & (t <= hi)
        if before.sum() < min_samples or after.sum() < min_samples:
            continue
        pb, vb = fit_parabola(t[before], positions[before], tk)
        pa, va = fit_parabola(t[after], positions[after], tk)
        tc = _contact_time(at, pb, vb, tk, radius)
        b_c, vb_c = _flight(pb, vb, tc - tk)
        _, va_c = _flight(pa, va, tc - tk)
        s = at(tc)
        vs = (
            np.zeros(3)
            if surface is None
            else face_velocity(surface, *joints.at(tc), b_c - radius * s.normal)
        )
        approach = float(s.normal @ (vb_c - vs))
        separation = float(s.normal @ (va_c - vs))
        if approach >= 0.0 or separation <= 0.0:
            continue   # not a bounce off this face (a graze, or the ball passed behind it)
        out.append(ImpactEstimate(tc, name, -separation / approach, -approach, separation))
    return out


def _contact_time(at: Callable[[float], Surface], p0: Array, v0: Array, t0: float, radius: float,
                  span: float = 0.02) -> float:
    """Where the incoming flight's gap to the face is zero, by bisection in [t0 - span, t0 +
    span]."""
    def gap(tt: float) -> float:
        return _gap(at(tt), _flight(p0, v0, tt - t0)[0], radius)

    lo, hi = t0 - span, t0 + span
    if gap(lo) <= 0.0 or gap(hi) > 0.0:
        return t0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def summarize(impacts: Sequence[ImpactEstimate]) -> list[RestitutionSummary]:
    """Median alpha per face (with 1.4826 MAD and count), faces in order of first impact."""
    out = []
    for name in dict.fromkeys(i.surface for i in impacts):
        values = np.array([i.restitution for i in impacts if i.surface == name])
        med = float(np.median(values))
        out.append(
            RestitutionSummary(
                name, med, float(1.4826 * np.median(np.abs(values - med))), len(values)
            )
        )
    return out


__all__ = ['GRAVITY', 'ImpactEstimate', 'JointTrack', 'RestitutionSummary', 'estimate_impacts',
           'face_velocity', 'fit_parabola', 'summarize']
