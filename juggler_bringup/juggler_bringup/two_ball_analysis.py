"""Two-juggle scores from a bag's ground truth: per ball and for the pair (no rclpy).

Per ball (from :func:`bag_analysis.analyze_bag`): strikes, drops, longest run, apex errors against
that ball's own set point after its first ``skip`` strikes. The pair:

* phase difference from anti-phase at each paddle impact once both balls are juggled:
  (gap since the other ball's impact) / (sum of the last two gaps) - 1/2, in periods
  (0: anti-phase; an impact following one of the same ball counts as -1/2, the pattern broke);
* identity swaps: along each observer track, how often the truth ball it is nearest changes
  (while the two truth balls are more than ``swap_margin`` apart, so a crossing is not a swap);
* ball-ball contacts (impacts with body ``ball``, one per touching pair).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from juggler_bringup.bag_analysis import RunAnalysis, analyze_bag, apex_stats
from juggler_bringup.bag_analysis.reading import read_bag

SET_POINTS_KEY = 'apex_set_points'


def parse_set_points(value: str | None) -> list[tuple[float, float, float]]:
    """``"x,y,z;x,y,z"`` -> per-ball set points (ball id = position in the list)."""
    if not value:
        return []
    out = []
    for part in value.split(';'):
        numbers = [float(x) for x in part.split(',')]
        if len(numbers) != 3:
            raise ValueError(f'apex set point {part!r}: expected x,y,z')
        out.append((numbers[0], numbers[1], numbers[2]))
    return out


@dataclass
class BallScore:
    ball_id: int
    strikes: int
    drops: int
    longest_run: int
    set_point: tuple[float, float, float] | None
    apex_height_rms_error: float | None = None
    apex_horizontal_rms_error: float | None = None
    apex_height_mean_error: float | None = None


@dataclass
class PairScore:
    #: time of each paddle impact (after both balls were struck once) and its anti-phase error
    phase_times: list[float] = field(default_factory=list)
    phase_errors: list[float] = field(default_factory=list)
    settled_after: float | None = None     # first time from which |error| <= 0.1 for good
    settled_max_error: float | None = None
    settled_rms_error: float | None = None
    swaps: int = 0
    ball_contacts: int = 0


@dataclass
class TwoBallAnalysis:
    run: RunAnalysis
    balls: dict[int, BallScore]
    pair: PairScore


def anti_phase_errors(impacts: Sequence[tuple[float, int]]) -> tuple[list[float], list[float]]:
    """impacts: (t, ball) of paddle impacts in time order -> (times, errors) from the third on."""
    times, errors = [], []
    for k in range(2, len(impacts)):
        (ta, _), (tb, bb), (tc, bc) = impacts[k - 2], impacts[k - 1], impacts[k]
        times.append(tc)
        errors.append(-0.5 if bc == bb else (tc - tb) / (tc - ta) - 0.5)
    return times, errors


def _swaps(bag: Path, swap_margin: float) -> tuple[int, dict[str, str]]:
    contents = read_bag(bag)
    truth, states = contents.truth, contents.states
    ids = sorted(truth)
    if len(ids) < 2:
        return 0, contents.custom
    arrays = {k: truth[k].arrays() for k in ids}
    swaps = 0
    for track in states.values():
        te, pe, _ = track.arrays()
        nearest = []
        for t, p in zip(te, pe):
            d = {}
            for k, (tt, pt, _) in arrays.items():
                if tt[0] <= t <= tt[-1]:
                    d[k] = np.linalg.norm(pt[min(np.searchsorted(tt, t), tt.size - 1)] - p)
            if len(d) < 2:
                continue
            (k0, d0), (_, d1) = sorted(d.items(), key=lambda kv: kv[1])[:2]
            if d1 - d0 > swap_margin:
                nearest.append(k0)
        swaps += int(np.count_nonzero(np.diff(nearest))) if len(nearest) > 1 else 0
    return swaps, contents.custom


def analyze_two_ball(
    bag: str | Path,
    set_points: Sequence[Sequence[float]] | None = None,
    skip: int = 10,
    settle_tolerance: float = 0.1,
    swap_margin: float = 0.05,
) -> TwoBallAnalysis:
    bag = Path(bag)
    run = analyze_bag(bag)
    swaps, custom = _swaps(bag, swap_margin)
    custom_points = (
        parse_set_points(custom.get(SET_POINTS_KEY)) if set_points is None else set_points
    )
    balls = {}
    for ball_id, b in run.balls.items():
        sp = tuple(custom_points[ball_id]) if ball_id < len(custom_points) else run.apex_set_point
        score = BallScore(ball_id, b.strikes, b.drops, b.longest_run, sp)
        if sp is not None:
            st = apex_stats(b.apexes, sp, skip=skip)
            score.apex_height_rms_error = st.height_rms_error
            score.apex_horizontal_rms_error = st.horizontal_rms_error
            score.apex_height_mean_error = (
                None if st.height_mean is None else st.height_mean - sp[2]
            )
        balls[ball_id] = score
    pair = PairScore()
    paddle = sorted(
        (i.t, i.ball_id) for b in run.balls.values() for i in b.impacts if i.body == "paddle"
    )
    first_both = max(
        (min((t for t, k in paddle if k == ball), default=np.inf) for ball in (0, 1)),
        default=np.inf,
    )
    pair.phase_times, pair.phase_errors = (
        anti_phase_errors([x for x in paddle if x[0] >= first_both - 1.0])
        if np.isfinite(first_both)
        else ([], [])
    )
    err = np.abs(np.asarray(pair.phase_errors))
    if err.size:
        outside = np.flatnonzero(err > settle_tolerance)
        start = 0 if outside.size == 0 else int(outside[-1]) + 1
        if start < err.size:
            pair.settled_after = pair.phase_times[start]
            pair.settled_max_error = float(err[start:].max())
            pair.settled_rms_error = float(np.sqrt(np.mean(err[start:] ** 2)))
    contacts = defaultdict(int)
    for b in run.balls.values():
        for i in b.impacts:
            if i.body == 'ball':
                contacts[round(i.t, 4)] += 1
    pair.ball_contacts = len(contacts)
    pair.swaps = swaps
    return TwoBallAnalysis(run, balls, pair)


def _cm(x: float | None) -> str:
    return 'n/a' if x is None else f'{100 * x:.2f} cm'


def format_two_ball(a: TwoBallAnalysis) -> str:
    lines = ['two-juggle:']
    for b in a.balls.values():
        lines.append(
            f"  ball {b.ball_id}: {b.strikes} strikes, {b.drops} drops, longest run "
            f"{b.longest_run}, "
            f"apex RMS height {_cm(b.apex_height_rms_error)} (mean "
            f"{_cm(b.apex_height_mean_error)}), "
            f"horizontal {_cm(b.apex_horizontal_rms_error)} after the first strikes"
        )
    p = a.pair
    settled = (
        "never within 0.1 period"
        if p.settled_after is None
        else f"within 0.1 period of anti-phase from t = {p.settled_after:.2f} s: max "
            f"{p.settled_max_error:.3f}, "
        f"RMS {p.settled_rms_error:.3f} period"
    )
    lines.append(f'  pair: {len(p.phase_errors)} impacts with a phase; {settled}; '
                 f'{p.swaps} identity swaps; {p.ball_contacts} ball-ball contacts')
    return '\n'.join(lines)


def write_two_ball_plots(a: TwoBallAnalysis, out_dir: str | Path) -> list[Path]:
    """Both heights against time (the paper's Fig. 5, working) and the phase error against time."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(10, 3.5))
    for key, series in sorted(a.run.series.items()):
        if key.startswith('truth/'):
            t, p, _ = series
            ax.plot(t, p[:, 2], lw=0.8, label=f'ball {key.split("/")[1]}')
    ax.set_xlabel('t (s)')
    ax.set_ylabel('ball centre height (m)')
    ax.set_title('two-juggle: heights against time (truth)')
    ax.legend(loc='upper right')
    heights = out / 'two_ball_heights.png'
    fig.tight_layout()
    fig.savefig(heights, dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(10, 3))
    ax.plot(a.pair.phase_times, a.pair.phase_errors, '.-', lw=0.6)
    ax.axhspan(-0.1, 0.1, color='0.9')
    ax.set_xlabel('t (s)')
    ax.set_ylabel('phase from anti-phase (period)')
    ax.set_ylim(-0.55, 0.55)
    phase = out / 'two_ball_phase.png'
    fig.tight_layout()
    fig.savefig(phase, dpi=120)
    plt.close(fig)
    return [heights, phase]


__all__ = [
    "BallScore",
    "PairScore",
    "SET_POINTS_KEY",
    "TwoBallAnalysis",
    "analyze_two_ball",
    "anti_phase_errors",
    "format_two_ball",
    "parse_set_points",
    "write_two_ball_plots",
]
