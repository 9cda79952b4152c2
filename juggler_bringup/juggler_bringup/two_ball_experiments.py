"""``juggler experiment two_ball``: the two-juggle through the graph (issue 16's figures).

    juggler experiment two_ball --releases 20 [--strikes 10] [--phase-gain 0] [--ablation]
    juggler experiment two_ball --long 1000
    juggler experiment two_ball --kicks 10 [--kick-speed 0.2]

* ``--releases N``: N runs, the second ball released at phase differences k / N (k = 0 .. N-1:
  in phase included), each run until both balls have ``--strikes`` strikes after the release;
  a release is *caught* when both balls reach them with no drop of either. ``--ablation`` runs
  the same releases again with the phase regulation off (the pure eqs. 15-16 law).
* ``--long S``: one run until each ball has S strikes (or one drops): per-ball apex errors after
  its first 10 strikes, the pair's phase, identity swaps, ball-ball contacts.
* ``--kicks N``: N horizontal velocity kicks (``--kick-speed``, a direction drawn from the seed),
  alternately to ball 0 and ball 1, each on the rise after a paddle impact (the simulator's
  kick schedule, juggler_sim.ball_kick), ``--kick-spacing`` strikes of ball 0 apart, in one
  run released in anti-phase; a kick is *recovered* when neither ball drops through the kicked
  ball's next ``--window`` strikes and the last of those flights peaks within ``--tolerance``
  of its set point horizontally. A drop ends the run; the kicks not yet landed go on in a new
  run (the next seed).

Scores from the bag's /sim/ball_truth and /sim/impacts (:mod:`juggler_bringup.two_ball_analysis`).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from juggler_bringup.bag_analysis import KickOutcome, kick_outcome
from juggler_bringup.experiments.harness import GraphRun, run_retrying, seed_overrides
from juggler_bringup.scoring import is_drop, is_strike
from juggler_bringup.two_ball_analysis import TwoBallAnalysis, analyze_two_ball, format_two_ball
from juggler_sim.ball_kick import Kick

SCENARIO = 'two_ball'
#: ball 0's period at the scenario's 0.62 m apex (0.55 m above the impact height), s
PERIOD = 0.67
#: the release comes after ball 0's 4th impact: ~2.8-3.4 s
RELEASE_BY = 3.5
#: the first kick comes on the rise after ball 0's 14th strike (ball 1 has ~9 by then)
FIRST_KICK = 14
#: ball 1's paddle impacts trail ball 0's by this many: released after ball 0's 4th impact, it
#: is first struck between ball 0's 5th and 6th (anti-phase release)
BALL1_TRAILS = 5
#: runs of the kick experiment at most (a drop ends a run; the rest go on in the next one)
KICK_RUNS = 3


@dataclass
class Trial:
    name: str
    release_phase: float
    phase_gain: float
    analysis: TwoBallAnalysis
    strikes_needed: int

    @property
    def caught(self) -> bool:
        b = self.analysis.balls
        return (len(b) == 2 and all(x.drops == 0 for x in b.values())
                and b[1].strikes >= self.strikes_needed
                and self._strikes_after_release(0) >= self.strikes_needed)

    def _strikes_after_release(self, ball: int) -> int:
        t1 = min((i.t for i in self.analysis.run.balls[1].impacts), default=float('inf'))
        return sum(
            1 for i in self.analysis.run.balls[ball].impacts if i.body == "paddle" and i.t >= t1
        )

    def line(self) -> str:
        b = self.analysis.balls
        p = self.analysis.pair
        final = abs(p.phase_errors[-1]) if p.phase_errors else float('nan')
        return (
            f"[{self.name}] release phase {self.release_phase:.3f}, phase gain "
            f"{self.phase_gain:g}: "
            f"{'CAUGHT' if self.caught else 'missed'}; strikes {b[0].strikes if 0 in b else 0}/"
            f"{b[1].strikes if 1 in b else 0}, drops "
            f"{b[0].drops if 0 in b else 0}/{b[1].drops if 1 in b else 0}, "
            f"last |phase error| {final:.3f} period, ball-ball contacts {p.ball_contacts}"
        )


def trial(
    name: str,
    out_dir: Path,
    seed: int,
    release_phase: float,
    phase_gain: float,
    strikes: int,
    extra: list[str] | None = None,
    skip: int = 10,
) -> Trial:
    overrides = [*seed_overrides(seed), f'juggler_sim.release_phase={release_phase}',
                 f'mirror_law.phase_gain={phase_gain}', *(extra or [])]
    max_sim = RELEASE_BY + (strikes + 1) * PERIOD

    def attempt():
        with GraphRun(name, overrides, out_dir, scenario=SCENARIO) as run:
            run.until(lambda: run.probe.drops + run.probe.other_drops > 0, max_sim=max_sim)
            return run.finish(None)

    result = run_retrying(attempt)
    return Trial(name, release_phase, phase_gain, analyze_two_ball(result.bag, skip=skip), strikes)


def _releases(args: argparse.Namespace, phase_gain: float, tag: str) -> list[Trial]:
    trials = []
    for k in range(args.releases):
        phase = k / args.releases
        t = trial(f'{tag}_{k:02d}', args.out, args.seed + k, phase, phase_gain, args.strikes)
        print(t.line(), flush=True)
        trials.append(t)
    caught = sum(t.caught for t in trials)
    print(f'two_ball releases ({tag}, phase gain {phase_gain:g}): caught {caught} of {len(trials)} '
          f'(both balls >= {args.strikes} strikes after the release, no drop)', flush=True)
    return trials


@dataclass
class KickTrial:
    ball: int
    delta_velocity: tuple[float, float, float]
    outcome: KickOutcome
    other_dropped: bool
    run: str

    @property
    def recovered(self) -> bool:
        return self.outcome.recovered and not self.other_dropped


def _window_end(impacts, t: float, window: int) -> float:
    """Time of the ``window``-th strike after ``t`` (inf if the run ended first)."""
    strikes = [i.t for i in impacts if i.t > t and is_strike(i.body)]
    return strikes[window - 1] if len(strikes) >= window else math.inf


def _dropped_between(impacts, t0: float, t1: float) -> bool:
    previous = None
    for i in impacts:
        if t0 < i.t <= t1 and is_drop(previous, i.body):
            return True
        previous = i.body
    return False


def _kick_run(args: argparse.Namespace, name: str, seed: int,
              plan: list[tuple[int, tuple[float, float, float]]]) -> list[KickTrial]:
    """One run with ``plan``'s kicks (ball, dv); the trials of the kicks that landed."""
    kicks = [Kick(ball, FIRST_KICK + j * args.kick_spacing - (BALL1_TRAILS if ball else 0), dv)
             for j, (ball, dv) in enumerate(plan)]
    end_at = FIRST_KICK + (len(plan) - 1) * args.kick_spacing + args.window + 2
    overrides = [*seed_overrides(seed), f'juggler_sim.release_phase={args.release_phase}',
                 f'mirror_law.phase_gain={args.phase_gain}']

    def attempt():
        with GraphRun(name, overrides, args.out, scenario=SCENARIO, kicks=kicks) as run:
            run.until(lambda: run.probe.drops + run.probe.other_drops > 0
                      or run.probe.strikes >= end_at,
                      max_sim=RELEASE_BY + (end_at + 2) * PERIOD)
            return run.finish(None)

    result = run_retrying(attempt)
    return score_kicks(analyze_two_ball(result.bag), result.probe_kicks, result.kicked_balls,
                       [dv for _, dv in plan], name, args.window, args.tolerance)


def score_kicks(a: TwoBallAnalysis, times: list[float], balls: list[int],
                delta_velocities: list[tuple[float, float, float]], name: str,
                window: int = 10, tolerance: float = 0.02) -> list[KickTrial]:
    """One trial per kick that landed (sim time, ball), in the order they landed."""
    trials = []
    for t, ball, dv in zip(times, balls, delta_velocities):
        mine, other = a.run.balls[ball], a.run.balls.get(1 - ball)
        o = kick_outcome(mine.impacts, mine.apexes, t, a.balls[ball].set_point,
                         window=window, tolerance=tolerance)
        end = _window_end(mine.impacts, t, window)
        other_dropped = other is not None and _dropped_between(
            other.impacts, t, end if math.isfinite(end) else a.run.t_end)
        trials.append(KickTrial(ball, dv, o, other_dropped, name))
    return trials


def _kicks(args: argparse.Namespace) -> list[KickTrial]:
    rng = np.random.default_rng(args.seed)
    angles = rng.uniform(-math.pi, math.pi, args.kicks)
    plan = [(k % 2, (args.kick_speed * math.cos(a), args.kick_speed * math.sin(a), 0.0))
            for k, a in enumerate(angles)]
    trials: list[KickTrial] = []
    for r in range(KICK_RUNS):
        if len(trials) == len(plan):
            break
        trials += _kick_run(args, f'kicks_{r}', args.seed + r, plan[len(trials):])
    print(f'\ntwo_ball kicks: {args.kick_speed} m/s horizontal, random direction (seed '
          f'{args.seed}), alternately to ball 0 and ball 1 while rising; recovered = neither '
          f'ball drops within the kicked ball\'s next {args.window} strikes and the last flight '
          f'of them within {args.tolerance * 100:.0f} cm of its set point horizontally')
    print('  trial  ball  run       t kick s  peak xy err cm  final xy err cm  drop  other '
          'drop  recovered')
    for k, tr in enumerate(trials):
        o = tr.outcome
        peak = 'n/a' if o.peak_horizontal_error is None else f'{100 * o.peak_horizontal_error:.2f}'
        final = ('n/a' if o.final_horizontal_error is None
                 else f'{100 * o.final_horizontal_error:.2f}')
        print(f'  {k + 1:5d}  {tr.ball:4d}  {tr.run:8s}  {o.t_kick:8.2f}  {peak:>14}  '
              f'{final:>15}  {"yes" if o.dropped else "no":>4}  '
              f'{"yes" if tr.other_dropped else "no":>10}  '
              f'{"yes" if tr.recovered else ("INCOMPLETE" if not o.complete else "no"):>9}')
    print(f'  recovered with both balls up: {sum(t.recovered for t in trials)} of {len(plan)} '
          f'({len(plan) - len(trials)} kicks never landed)', flush=True)
    return trials


def exp_two_ball(args: argparse.Namespace) -> int:
    if args.kicks:
        _kicks(args)
        return 0
    if args.long:
        strikes = args.long
        name = f'long_{strikes}'
        overrides = [*seed_overrides(args.seed), f'juggler_sim.release_phase={args.release_phase}',
                     f'mirror_law.phase_gain={args.phase_gain}']

        def attempt():
            with GraphRun(name, overrides, args.out, scenario=SCENARIO) as run:
                run.until(lambda: run.probe.drops + run.probe.other_drops > 0
                          or run.probe.strikes >= strikes + 4,
                          max_sim=RELEASE_BY + (2 * strikes + 10) * PERIOD / 2 + 5.0,
                          max_wall=args.max_wall * 60.0 if args.max_wall else None)
                return run.finish(None)

        a = analyze_two_ball(run_retrying(attempt).bag)
        print(format_two_ball(a), flush=True)
        if args.plots:
            from juggler_bringup.two_ball_analysis import write_two_ball_plots
            for path in write_two_ball_plots(a, args.out / 'plots'):
                print(f'wrote {path}')
        return 0
    _releases(args, args.phase_gain, 'regulated' if args.phase_gain else 'pure')
    if args.ablation:
        _releases(args, 0.0, 'pure')
    return 0


def add_parser(add) -> None:
    """Register the experiment with experiments.build_parser's ``add``."""
    p = add('two_ball', 'the two-juggle: release phases, ablation, a long run', exp_two_ball)
    p.add_argument('--releases', type=int, default=20, help='release phases k / N (20)')
    p.add_argument(
        "--strikes", type=int, default=10, help="strikes of each ball after the release (10)"
    )
    p.add_argument(
        "--phase-gain",
        type=float,
        default=1.0,
        help="phase regulation gain (1; 0 = eqs. 15-16 alone)",
    )
    p.add_argument(
        "--ablation", action="store_true", help="the releases again with the regulation off"
    )
    p.add_argument('--long', type=int, default=0, metavar='STRIKES',
                   help='one long run to STRIKES strikes of each ball instead of the releases')
    p.add_argument('--release-phase', type=float, default=0.5,
                   help='--long, --kicks: release phase (0.5)')
    p.add_argument('--max-wall', type=float, help='--long: stop after this many wall minutes')
    p.add_argument('--plots', action='store_true', help='--long: heights and phase plots')
    p.add_argument('--kicks', type=int, default=0, metavar='N',
                   help='N kicks, alternately to ball 0 and ball 1, instead of the releases')
    p.add_argument('--kick-speed', type=float, default=0.2, help='--kicks: m/s (0.2)')
    p.add_argument('--kick-spacing', type=int, default=12,
                   help='--kicks: strikes of ball 0 between kicks (12)')
    p.add_argument('--window', type=int, default=10,
                   help='--kicks: strikes of the kicked ball without a drop (10)')
    p.add_argument('--tolerance', type=float, default=0.02,
                   help='--kicks: horizontal error of the last flight, m (0.02)')


__all__ = ['KickTrial', 'Trial', 'add_parser', 'exp_two_ball', 'trial']
