"""Wall-juggling scores of one ball from its impacts and truth (the paper's sec. 5 figures).

Racket hits, wall hits and runs as :mod:`juggler_bringup.scoring` defines them; the hit point
(ball centre at the racket hit) of each wall hit against the target (x_bd, y_bd) and the apex of
each wall flight against the height set point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..scoring import (
    BALL_RADIUS,
    Impact,
    apex_between,
    count_drops,
    hit_point,
    hit_point_errors,
    longest_wall_run,
    wall_hit_flags,
    wall_runs,
)
from .statistics import rms

PAPER_WALL_TARGET = (0.65, -0.25)
"""(x_bd, y_bd) of the wall-juggling paper (sec. 5): the target when the bag does not name one."""
#: wall hits left out of the hit-point and apex statistics (the wall phase converging)
WALL_SKIP = 5


@dataclass(frozen=True)
class WallHit:
    """A wall hit: its hit point (scoring.hit_point, m), the apex of the flight it ended
    (highest ball-centre z since the strike before; None if the truth does not cover it) and
    its place in the current run of wall hits (1, 2, ...)."""

    t: float
    position: tuple[float, float, float]
    apex: float | None
    run_index: int


@dataclass
class WallAnalysis:
    """Wall-juggling scores of one ball from the ground truth.

    Errors are hit point minus target (x, y), over the wall hits after the first ``skip``;
    apex errors against ``apex_set_point`` (the height loop's set point), over the same hits.
    """

    target: tuple[float, float]
    apex_set_point: float | None
    skip: int
    racket_hits: int = 0
    wall_hits: int = 0
    consecutive_wall_hits: int = 0
    drops: int = 0
    hits: list[WallHit] = field(default_factory=list)
    hit_error_mean: tuple[float, float] | None = None
    hit_error_rms: tuple[float, float] | None = None
    hit_error_max: tuple[float, float] | None = None
    apex_mean: float | None = None
    apex_std: float | None = None
    apex_rms_error: float | None = None


def wall_analysis(impacts: Sequence[Impact],
                  truth: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
                  target: Sequence[float] = PAPER_WALL_TARGET,
                  apex_set_point: float | None = None, skip: int = WALL_SKIP,
                  radius: float = BALL_RADIUS) -> WallAnalysis:
    """Score one ball's wall juggling from its impacts (time order) and truth (t, p, v)."""
    bodies = [i.body for i in impacts]
    out = WallAnalysis(target=(float(target[0]), float(target[1])),
                       apex_set_point=apex_set_point, skip=skip)
    strikes = wall_hit_flags(bodies)
    out.racket_hits = len(strikes)
    out.consecutive_wall_hits = longest_wall_run(bodies)
    out.drops = count_drops(bodies)
    previous_strike = {k: impacts[j].t for (j, _), (k, _) in zip(strikes[:-1], strikes[1:])}
    for k, run in wall_runs(bodies):
        impact = impacts[k]
        apex = None
        if truth is not None:
            found = apex_between(*truth, previous_strike.get(k, -math.inf), impact.t)
            apex = found[1][2] if found else None
        out.hits.append(WallHit(impact.t, hit_point(impact, radius), apex, run))
    out.wall_hits = len(out.hits)
    kept = out.hits[skip:]
    if kept:
        mean, rms_e, max_e = hit_point_errors([h.position for h in kept], out.target)
        out.hit_error_mean = tuple(float(x) for x in mean)
        out.hit_error_rms = tuple(float(x) for x in rms_e)
        out.hit_error_max = tuple(float(x) for x in max_e)
        apexes = np.array([h.apex for h in kept if h.apex is not None])
        if apexes.size:
            out.apex_mean, out.apex_std = float(apexes.mean()), float(apexes.std())
            if apex_set_point is not None:
                out.apex_rms_error = rms(apexes - apex_set_point)
    return out


def format_wall(wall: WallAnalysis) -> list[str]:
    """A person's summary lines of a :class:`WallAnalysis`."""
    lines = [f'  wall juggling: {wall.racket_hits} racket hits, {wall.wall_hits} wall hits, '
             f'{wall.consecutive_wall_hits} consecutive without a drop, {wall.drops} drops']
    if wall.hit_error_mean is not None:
        (mx, my), (rx, ry) = wall.hit_error_mean, wall.hit_error_rms
        ax, ay = wall.hit_error_max
        lines.append(f'  hit point (ball centre) - ({wall.target[0]:.3f}, {wall.target[1]:.3f}) '
                     f'over {wall.wall_hits - wall.skip} wall hits after the first {wall.skip}: '
                     f'mean ({mx * 100:+.2f}, {my * 100:+.2f}) cm, RMS ({rx * 100:.2f}, '
                     f'{ry * 100:.2f}) cm, max |e| ({ax * 100:.2f}, {ay * 100:.2f}) cm')
    if wall.apex_mean is not None:
        text = f'  wall-flight apex {wall.apex_mean:.4f} m mean, {wall.apex_std:.4f} m std'
        if wall.apex_rms_error is not None:
            text += (f', RMS error to the set point {wall.apex_set_point:.3f} m '
                     f'{wall.apex_rms_error * 100:.2f} cm')
        lines.append(text)
    return lines
