"""``juggler experiment two_ball``: the two-juggle through the graph (issue 16's figures).

    juggler experiment two_ball --releases 20 [--strikes 10] [--phase-gain 0] [--ablation]
    juggler experiment two_ball --long 1000

* ``--releases N``: N runs, the second ball released at phase differences k / N (k = 0 .. N-1:
  in phase included), each run until both balls have ``--strikes`` strikes after the release;
  a release is *caught* when both balls reach them with no drop of either. ``--ablation`` runs
  the same releases again with the phase regulation off (the pure eqs. 15-16 law).
* ``--long S``: one run until each ball has S strikes (or one drops): per-ball apex errors after
  its first 10 strikes, the pair's phase, identity swaps, ball-ball contacts.

Scores from the bag's /sim/ball_truth and /sim/impacts (:mod:`juggler_bringup.two_ball_analysis`).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from juggler_bringup.experiments.harness import GraphRun, run_retrying, seed_overrides
from juggler_bringup.two_ball_analysis import TwoBallAnalysis, analyze_two_ball, format_two_ball

SCENARIO = 'two_ball'
#: ball 0's period at the scenario's 0.62 m apex (0.55 m above the impact height), s
PERIOD = 0.67
#: the release comes after ball 0's 4th impact: ~2.8-3.4 s
RELEASE_BY = 3.5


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


def exp_two_ball(args: argparse.Namespace) -> int:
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
    p.add_argument('--release-phase', type=float, default=0.5, help='--long: release phase (0.5)')
    p.add_argument('--max-wall', type=float, help='--long: stop after this many wall minutes')
    p.add_argument('--plots', action='store_true', help='--long: heights and phase plots')


__all__ = ['Trial', 'add_parser', 'exp_two_ball', 'trial']
