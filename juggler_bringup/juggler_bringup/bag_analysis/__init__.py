"""Analyse a juggling run from its bag: impacts, drops, apexes, return map, observer error.

Core package (no rclpy). Inputs: ``/sim/ball_truth`` (BallStateArray, ground truth),
``/sim/impacts`` (ImpactEvent), ``/ball/states`` (BallStateArray, observer estimate; optional).
What counts as a strike, a drop, a wall hit, a hit point and an apex is
:mod:`juggler_bringup.scoring`'s.

- :mod:`.reading`: the bag's topics and custom data,
- :mod:`.per_ball`: one ball's counts, apexes, return map (:class:`BallAnalysis`),
- :mod:`.wall`: wall-juggling scores (:class:`WallAnalysis`),
- :mod:`.observer`: observer tracks against the truth (:class:`ObserverError`),
- :mod:`.statistics`: the experiments' statistics over apexes and impacts.

Example::

    run = analyze_bag('runs/run1', apex_set_point=(0.0, 0.0, 0.6))
    print(run.to_json())
    write_plots(run, 'runs/run1/plots')     # juggler_bringup.bag_plots
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

from ..scoring import BALL_RADIUS, STRIKERS, Apex, Impact, count_drops, struck_apexes
from .observer import IMPACT_GUARD, ObserverError, flight_velocity, observer_errors
from .per_ball import BallAnalysis, analyse_ball
from .reading import (
    APEX_SET_POINT_KEY,
    IMPACTS_TOPIC,
    STATES_TOPIC,
    TRUTH_TOPIC,
    WALL_TARGET_KEY,
    parse_set_point,
    parse_wall_target,
    read_bag,
    read_joint_states,
    stamp_seconds,
)
from .statistics import (
    ApexStats,
    KickOutcome,
    apex_errors,
    apex_levels,
    apex_stats,
    distinct_levels,
    flights_after,
    kick_outcome,
    orbit_period,
    settling_index,
)
from .wall import PAPER_WALL_TARGET, WALL_SKIP, WallAnalysis, WallHit, format_wall, wall_analysis

__all__ = [
    'APEX_SET_POINT_KEY', 'BALL_RADIUS', 'IMPACTS_TOPIC', 'IMPACT_GUARD', 'PAPER_WALL_TARGET',
    'STATES_TOPIC', 'STRIKERS', 'TRUTH_TOPIC', 'WALL_SKIP', 'WALL_TARGET_KEY',
    'Apex', 'ApexStats', 'BallAnalysis', 'Impact', 'KickOutcome', 'ObserverError',
    'RunAnalysis', 'WallAnalysis', 'WallHit',
    'analyze_bag', 'apex_errors', 'apex_levels', 'apex_stats', 'count_drops', 'distinct_levels',
    'flight_velocity', 'flights_after', 'format_wall', 'kick_outcome', 'orbit_period',
    'parse_set_point', 'parse_wall_target', 'read_joint_states', 'settling_index',
    'stamp_seconds', 'struck_apexes', 'wall_analysis',
]


@dataclass
class RunAnalysis:
    """Everything :func:`analyze_bag` found; ``series`` holds the arrays the plots need."""

    bag: str
    t_start: float
    t_end: float
    apex_set_point: tuple[float, float, float] | None
    balls: dict[int, BallAnalysis]
    observer: list[ObserverError]
    series: dict[str, Any] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out.pop('series')
        out['balls'] = {str(k): v for k, v in out['balls'].items()}
        return out

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)


def analyze_bag(bag: str | Path,
                apex_set_point: str | Sequence[float] | None = None,
                wall_target: str | Sequence[float] | None = None) -> RunAnalysis:
    """Analyse one bag. ``apex_set_point`` (x, y, z, or a lone height) defaults to
    custom_data's value; ``wall_target`` (x_bd, y_bd) to custom_data's, else the paper's."""
    bag = Path(bag)
    contents = read_bag(bag)
    truth, impacts, custom = contents.truth, contents.impacts, contents.custom
    set_point = parse_set_point(apex_set_point) if apex_set_point is not None else \
        parse_set_point(custom.get(APEX_SET_POINT_KEY))
    target = (parse_wall_target(wall_target) or parse_wall_target(custom.get(WALL_TARGET_KEY))
              or PAPER_WALL_TARGET)
    by_ball: dict[int, list[Impact]] = defaultdict(list)
    for impact in impacts:
        by_ball[impact.ball_id].append(impact)
    series: dict[str, Any] = {}
    balls = {}
    for ball_id in sorted(set(truth) | set(by_ball)):
        balls[ball_id] = analyse_ball(ball_id, truth.get(ball_id), by_ball[ball_id], set_point,
                                      target)
        if truth.get(ball_id) and truth[ball_id].t:
            series[f'truth/{ball_id}'] = truth[ball_id].arrays()
    times = [t for tr in truth.values() for t in (tr.t[0], tr.t[-1]) if tr.t]
    observer = observer_errors(truth, contents.states, series, impacts)
    return RunAnalysis(str(bag), min(times, default=0.0), max(times, default=0.0), set_point,
                       balls, observer, series)
