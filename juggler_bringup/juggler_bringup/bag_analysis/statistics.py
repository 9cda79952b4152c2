"""Statistics over one ball's apexes and impacts: apex errors, settling, orbit period, kicks.

The experiments' figures (juggler_bringup.experiments) are computed here from a
:class:`~juggler_bringup.bag_analysis.BallAnalysis`'s apexes and impacts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..scoring import Apex, Impact, is_drop, is_strike, struck_apexes


def rms(values: np.ndarray) -> float:
    """Root mean square of ``values``."""
    return float(np.sqrt(np.mean(np.square(values))))


@dataclass(frozen=True)
class ApexStats:
    """Apex errors of the striker-started flights against a set point (None: no flights)."""

    flights: int
    height_mean: float | None = None
    height_rms_error: float | None = None
    horizontal_rms_error: float | None = None


def apex_errors(apexes: Sequence[Apex], set_point: Sequence[float]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Per apex: signed height error (m) and horizontal distance (m) to ``set_point`` (x, y, z)."""
    if not apexes:
        return np.zeros(0), np.zeros(0)
    pos = np.array([a.position for a in apexes], dtype=float)
    height = pos[:, 2] - set_point[2]
    horizontal = np.hypot(pos[:, 0] - set_point[0], pos[:, 1] - set_point[1])
    return height, horizontal


def apex_stats(apexes: Sequence[Apex], set_point: Sequence[float], skip: int = 0) -> ApexStats:
    """Errors of the striker-started apexes after the first ``skip`` of them.

    ``skip = 10`` gives "after the first 10 impacts": the flight started by impact k is apex
    k (1-based) of the striker-started ones.
    """
    kept = struck_apexes(apexes)[skip:]
    if not kept:
        return ApexStats(0)
    height, horizontal = apex_errors(kept, set_point)
    return ApexStats(len(kept), float(np.mean([a.position[2] for a in kept])), rms(height),
                     rms(horizontal))


def _flight_start(apex: Apex, impact_times: np.ndarray) -> float:
    """Time of the last impact before the apex (-inf for the first flight)."""
    k = int(np.searchsorted(impact_times, apex.t)) - 1
    return float(impact_times[k]) if k >= 0 else -math.inf


def flights_after(apexes: Sequence[Apex], impacts: Sequence[Impact], t: float) -> list[Apex]:
    """Striker-started apexes whose flight began after time ``t`` (a set-point change, a kick)."""
    times = np.array(sorted(i.t for i in impacts))
    return [a for a in struck_apexes(apexes) if _flight_start(a, times) > t]


def settling_index(errors: Sequence[float], tolerance: float) -> int | None:
    """Index of the first error from which every later one stays within ``tolerance``.

    None when even the last one is outside (or there are none).
    """
    inside = np.abs(np.asarray(errors, dtype=float)) <= tolerance
    if inside.size == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return int(outside[-1] + 1) if outside.size else 0


def distinct_levels(heights: Sequence[float], tolerance: float = 0.01) -> list[float]:
    """Cluster centres of ``heights``: sorted values split where a gap exceeds ``tolerance``.

    One level is a period-one orbit, two a period-two orbit (Fig. 4 of the paper).
    """
    values = np.sort(np.asarray(heights, dtype=float))
    if values.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(values) > tolerance) + 1
    return [float(group.mean()) for group in np.split(values, cuts)]


def orbit_period(heights: Sequence[float], tolerance: float = 0.02,
                 max_period: int = 4) -> int | None:
    """Smallest p <= max_period for which apex k + p repeats apex k: RMS of h[k+p] - h[k] within
    ``tolerance`` (m). None: no short period (chaos, or still in its transient).

    Sturdier than counting levels near a period doubling, where noise is amplified and one
    branch of the orbit spreads wider than the gap a level count would use.
    """
    h = np.asarray(heights, dtype=float)
    for p in range(1, max_period + 1):
        if h.size < 2 * p:
            break
        if rms(h[p:] - h[:-p]) <= tolerance:
            return p
    return None


def apex_levels(heights: Sequence[float], period_tolerance: float = 0.02,
                level_gap: float = 0.01) -> tuple[int | None, list[float]]:
    """(period, levels): a periodic orbit's levels are the means of its p phases (sorted);
    without a short period, the gap clusters of :func:`distinct_levels`."""
    period = orbit_period(heights, period_tolerance)
    if period is None:
        return None, distinct_levels(heights, level_gap)
    h = np.asarray(heights, dtype=float)
    return period, sorted(float(h[j::period].mean()) for j in range(period))


@dataclass(frozen=True)
class KickOutcome:
    """What followed one velocity kick at ``t_kick``.

    ``recovered``: ``window`` striker impacts followed without a drop and the last flight of
    that window (started by the second-to-last of them) peaked within ``tolerance`` of the set
    point horizontally. ``complete`` is False when the run ended before the window did.
    """

    t_kick: float
    strikes: int
    dropped: bool
    complete: bool
    recovered: bool
    peak_horizontal_error: float | None
    final_horizontal_error: float | None
    flights_to_recover: int | None


def kick_outcome(impacts: Sequence[Impact], apexes: Sequence[Apex], t_kick: float,
                 set_point: Sequence[float], window: int = 10,
                 tolerance: float = 0.02) -> KickOutcome:
    """Score one kick (see :class:`KickOutcome`); the flight hit by the kick counts first."""
    before = [i.body for i in impacts if i.t <= t_kick]
    after = [i for i in impacts if i.t > t_kick]
    strikes = dropped = 0
    previous = before[-1] if before else None
    for impact in after:
        if is_drop(previous, impact.body):
            dropped = True
            break
        previous = impact.body
        if is_strike(impact.body):
            strikes += 1
            if strikes == window:
                break
    end = after[strikes - 1].t if strikes and not dropped else math.inf
    # the kicked flight (started before the kick) and the flights of the window
    flights = [a for a in struck_apexes(apexes) if a.t > t_kick and a.t < end]
    _, horizontal = apex_errors(flights, set_point)
    complete = dropped or strikes == window
    final = float(horizontal[-1]) if horizontal.size else None
    recovered = (complete and not dropped and final is not None and final <= tolerance)
    return KickOutcome(t_kick, strikes, dropped, complete, recovered,
                       float(horizontal.max()) if horizontal.size else None, final,
                       settling_index(horizontal, tolerance))
