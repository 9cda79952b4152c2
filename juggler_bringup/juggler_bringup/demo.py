"""`make demo`: run the main scenario as separate processes, record it, analyse the bag.

    python -m juggler_bringup.demo [SCENARIO] [--duration S]

Writes runs/demo-<time>/ (the bag, node logs, plots) and prints the run's summary.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from juggler_bringup import cli

DEFAULT_SCENARIO = 'one_ball'


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('scenario', nargs='?', default=DEFAULT_SCENARIO)
    parser.add_argument('--duration', type=float, default=20.0, help='sim seconds')
    parser.add_argument('--out', default='runs', help='folder for the run')
    args = parser.parse_args(argv)
    run_dir = Path(args.out) / f'demo-{time.strftime("%Y%m%d-%H%M%S")}'
    bag = run_dir / 'bag'
    code = cli.main(['run', args.scenario, '--duration', str(args.duration),
                     '--record', str(bag), '--log-dir', str(run_dir / 'logs')])
    if code != 0:
        return code
    print()
    return cli.main(['analyze', str(bag), '--plots', str(run_dir / 'plots')])


if __name__ == '__main__':
    sys.exit(main())
