"""Wall-juggling scores from a ball's impact sequence (simulator ground truth, /sim/impacts). No
ROS.

A *wall hit* is a racket hit whose flight before it met the wall; a run of them ends at a racket hit
without a wall rebound before it, or at a floor / arm contact (a drop).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

Array = np.ndarray
RACKET, WALL, DROPS = 'racket', 'wall', frozenset({'floor', 'arm'})


def wall_hit_flags(bodies: Sequence[str]) -> list[tuple[int, bool]]:
    """(index into ``bodies``, met the wall since the previous racket hit) for every racket hit."""
    out, wall = [], False
    for k, body in enumerate(bodies):
        if body == WALL:
            wall = True
        elif body == RACKET:
            out.append((k, wall))
            wall = False
        elif body in DROPS:
            wall = False
    return out


def consecutive_wall_hits(bodies: Sequence[str]) -> int:
    """Longest run of wall hits without a drop."""
    best = run = 0
    wall = False
    for body in bodies:
        if body == WALL:
            wall = True
        elif body == RACKET:
            run, wall = (run + 1 if wall else 0), False
        elif body in DROPS:
            run, wall = 0, False
        best = max(best, run)
    return best


def hit_point_errors(points: Array, target: Sequence[float]) -> tuple[Array, Array]:
    """Mean and RMS of the (x, y) hit points minus the target (m); NaN without points."""
    e = np.asarray(points, float).reshape(-1, 2) - np.asarray(target, float)
    if len(e) == 0:
        return np.full(2, np.nan), np.full(2, np.nan)
    return e.mean(axis=0), np.sqrt((e**2).mean(axis=0))


__all__ = ['consecutive_wall_hits', 'hit_point_errors', 'wall_hit_flags']
