"""One ball's scores: counts, hit points, apexes and their statistics, the return map."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..scoring import Apex, Impact, flight_apexes, hit_point, is_strike, struck_apexes, tally
from .reading import Track
from .wall import PAPER_WALL_TARGET, WallAnalysis, wall_analysis


@dataclass
class BallAnalysis:
    """Per-ball results (counts as juggler_bringup.scoring defines them). Apex statistics
    use the flights started by a strike."""

    ball_id: int
    strikes: int = 0
    drops: int = 0
    wall_hits: int = 0
    longest_run: int = 0
    impacts: list[Impact] = field(default_factory=list)
    apexes: list[Apex] = field(default_factory=list)
    apex_height_mean: float | None = None
    apex_height_std: float | None = None
    apex_height_rms_error: float | None = None
    apex_horizontal_mean: tuple[float, float] | None = None
    apex_horizontal_rms_error: float | None = None
    #: scoring.hit_point of every strike
    hit_points: list[tuple[float, float, float]] = field(default_factory=list)
    return_map: list[tuple[float, float]] = field(default_factory=list)
    #: wall juggling scores (None: the ball never made a wall hit)
    wall: WallAnalysis | None = None


def analyse_ball(ball_id: int, track: Track | None, impacts: list[Impact],
                 set_point: tuple[float, float, float] | None,
                 wall_target: Sequence[float] = PAPER_WALL_TARGET) -> BallAnalysis:
    """Score one ball from its truth track (None: not in the bag) and its impacts."""
    result = BallAnalysis(ball_id=ball_id, impacts=impacts)
    counts = tally([i.body for i in impacts])
    result.strikes, result.drops = counts.strikes, counts.drops
    result.wall_hits, result.longest_run = counts.wall_hits, counts.longest_run
    result.hit_points = [hit_point(i) for i in impacts if is_strike(i.body)]
    truth = track.arrays() if track is not None and track.t else None
    if result.wall_hits:
        result.wall = wall_analysis(impacts, truth, wall_target,
                                    set_point[2] if set_point else None)
    if truth is None:
        return result
    result.apexes = flight_apexes(*truth, impacts)
    struck = struck_apexes(result.apexes)
    if not struck:
        return result
    pos = np.array([a.position for a in struck])
    result.apex_height_mean = float(pos[:, 2].mean())
    result.apex_height_std = float(pos[:, 2].std())
    result.apex_horizontal_mean = (float(pos[:, 0].mean()), float(pos[:, 1].mean()))
    # Return map: consecutive flights, both started by a strike (a drop breaks the map).
    result.return_map = [
        (a.position[2], b.position[2]) for a, b in zip(result.apexes[:-1], result.apexes[1:])
        if is_strike(a.after_body) and is_strike(b.after_body)]
    if set_point is not None:
        result.apex_height_rms_error = float(np.sqrt(np.mean((pos[:, 2] - set_point[2]) ** 2)))
        if not math.isnan(set_point[0]):
            d2 = (pos[:, 0] - set_point[0]) ** 2 + (pos[:, 1] - set_point[1]) ** 2
            result.apex_horizontal_rms_error = float(np.sqrt(np.mean(d2)))
    return result
