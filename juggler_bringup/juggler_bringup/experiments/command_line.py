"""``juggler experiment``: the command line of the six experiments, and ``all`` of them."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from typing import Callable

from juggler_bringup import scenario as scenarios

from .bifurcation import exp_bifurcation
from .documented import DOCS_RESULTS, comparison_lines, documented_figures
from .juggle import exp_juggle
from .kicks import exp_kicks
from .observer import exp_observer
from .probe import ExperimentError
from .setpoints import SETPOINT_TABLE, exp_setpoints
from .wall import exp_wall

#: the order ``all`` runs them in
EXPERIMENTS = ('juggle', 'setpoints', 'kicks', 'bifurcation', 'observer', 'wall', 'realtime')

QUICK = {
    'juggle': {'impacts': 60},
    'setpoints': {'impacts': 18, 'count': 3, 'after': 12, 'change_at': 8.0},
    'kicks': {'trials': 4},
    'bifurcation': {'values': [0.04, 0.09, 0.12, 0.14], 'impacts': 24, 'last': 10},
    'observer': {'duration': 10.0},
    'wall': {'hits': 20},
    'realtime': {'duration': 30.0},
    'two_ball': {'releases': 4, 'strikes': 6},
    'faults': {'cuts': [0.5], 'loss': 0.0, 'kill': ['torque_controller']},
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='juggler experiment',
                                     description=sys.modules[__package__].__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest='experiment', required=True)

    def add(name: str, help_text: str, handler: Callable[[argparse.Namespace], int]
            ) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text)
        p.set_defaults(handler=handler)
        p.add_argument('--seed', type=int, default=0, help='seed of sim, camera and choices')
        p.add_argument('--out', type=Path, help=f'plots and bags (default runs/experiments/{name})')
        p.add_argument('--quick', action='store_true', help=f'smaller run: {QUICK[name]}')
        p.add_argument('--reuse', action='store_true',
                       help='analyse the bags of an earlier run where they exist (juggle runs)')
        return p

    p = add('juggle', 'one long juggle from a random drop', exp_juggle)
    p.add_argument('--impacts', type=int, default=1000, help='paddle impacts (default 1000)')
    p.add_argument('--apex-height', type=float, default=0.62, help='apex set point z, m')
    p.add_argument('--max-wall', type=float, help='stop after this many wall minutes')

    p = add('setpoints', 'apex errors over set points, and a change while juggling',
            exp_setpoints)
    p.add_argument('--impacts', type=int, default=25, help='impacts per set point (25)')
    p.add_argument('--count', type=int, default=len(SETPOINT_TABLE),
                   help=f'how many of the {len(SETPOINT_TABLE)} set points')
    p.add_argument('--change-at', type=float, default=10.0, help='sim s of the change (10)')
    p.add_argument('--after', type=int, default=20, help='impacts after the change (20)')

    p = add('kicks', 'horizontal velocity kicks while juggling', exp_kicks)
    p.add_argument('--trials', type=int, default=10)
    p.add_argument('--speed', type=float, default=0.3, help='kick, m/s (0.3)')
    p.add_argument('--spacing', type=int, default=10, help='impacts between kicks (10)')
    p.add_argument('--window', type=int, default=10, help='impacts without a drop (10)')
    p.add_argument('--tolerance', type=float, default=0.02, help='horizontal error, m (0.02)')

    p = add('bifurcation', 'kappa1 sweep: apex levels (Fig. 4)', exp_bifurcation)
    p.add_argument('--values', type=float, nargs='+',
                   default=[0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.14, 0.16])
    p.add_argument('--impacts', type=int, default=30, help='impacts per value (30)')
    p.add_argument('--last', type=int, default=15, help='flights per value in the diagram (15)')
    p.add_argument('--level-gap', type=float, default=0.01,
                   help='apex heights further apart than this are distinct levels, m (0.01)')
    p.add_argument('--period-tol', type=float, default=0.02,
                   help='RMS of apex k+p - apex k within this: period p, m (0.02)')

    p = add('observer', 'observer errors; dropped frames and track loss', exp_observer)
    p.add_argument('--duration', type=float, default=20.0, help='sim s per run (20)')
    p.add_argument('--drop-probability', type=float, default=0.1)
    p.add_argument('--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                   help='parameter override for both runs (repeatable), e.g. '
                        'ball_observer.process_noise=1e-4')

    p = add('wall', 'wall juggling: consecutive wall hits, hit points, apex (Fig. 8)', exp_wall)
    p.add_argument('--hits', type=int, default=500, help='wall hits in a row (500)')
    p.add_argument('--max-wall', type=float, help='stop after this many wall minutes')

    from juggler_bringup.realtime_experiment import add_parser as add_realtime
    add_realtime(add)

    from juggler_bringup.two_ball_experiments import add_parser as add_two_ball
    add_two_ball(add)

    from juggler_bringup.fault_experiment import add_parser as add_faults
    add_faults(add)

    p = sub.add_parser('all', help='every experiment in turn, its figures beside the documented')
    p.set_defaults(handler=None)
    p.add_argument('--seed', type=int, default=0, help='seed of sim, camera and choices')
    p.add_argument('--out', type=Path, help='one folder per experiment (default runs/experiments)')
    p.add_argument('--quick', action='store_true', help='every experiment with --quick')
    p.add_argument('--docs', type=Path, default=DOCS_RESULTS,
                   help=f'the documented figures (default {DOCS_RESULTS})')
    return parser


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f'signal {signum}')


def run_experiment(args: argparse.Namespace) -> int:
    """Run one parsed experiment; its figures land in ``args.figures`` (name -> text)."""
    if args.quick:
        for key, value in QUICK[args.experiment].items():
            setattr(args, key, value)
    args.out = (args.out or Path('runs/experiments') / args.experiment).resolve()
    args.out.mkdir(parents=True, exist_ok=True)
    args.figures = {}
    wall0 = time.monotonic()
    try:
        code = args.handler(args)
    except (ExperimentError, scenarios.ScenarioError) as exc:
        print(f'juggler experiment {args.experiment}: {exc}', file=sys.stderr)
        return 1
    print(f'{args.experiment}: {(time.monotonic() - wall0) / 60:.1f} min wall; plots and bags '
          f'in {args.out}', flush=True)
    return code


def run_all(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Every experiment in turn (a failed one does not stop the rest), then each figure
    beside the one ``args.docs`` gives for it."""
    documented = documented_figures(args.docs)
    out = (args.out or Path('runs/experiments')).resolve()
    measured: dict[str, str] = {}
    codes: dict[str, int] = {}
    wall0 = time.monotonic()
    for name in EXPERIMENTS:
        argv = [name, '--seed', str(args.seed), '--out', str(out / name)]
        one = parser.parse_args(argv + (['--quick'] if args.quick else []))
        print(f'\n===== juggler experiment {" ".join(argv)}{" --quick" if args.quick else ""}',
              flush=True)
        codes[name] = run_experiment(one)
        measured.update(one.figures)
    print(f'\n===== all experiments{" (quick)" if args.quick else ""}, seed {args.seed}: '
          f'{(time.monotonic() - wall0) / 60:.1f} min wall')
    for name, code in codes.items():
        print(f'  {name}: {"ok" if code == 0 else f"exit code {code}"}')
    print(f'\nfigures beside {args.docs}:')
    for line in comparison_lines(measured, documented, quick=args.quick):
        print(line)
    return max(codes.values(), default=0)


def main(argv: list[str] | None = None) -> int:
    signal.signal(signal.SIGTERM, _interrupt)   # kill PID stops the graph like Ctrl-C
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if args.experiment == 'all':
            return run_all(args, parser)
        return run_experiment(args)
    except KeyboardInterrupt:
        return 130
