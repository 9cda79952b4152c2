"""``juggler experiment realtime``: the graph in hardware-like real time, one process per node.

Runs each scenario with ``juggler run SCENARIO --realtime``, records the small topics (no
images), and reports from the bag: strikes, drops and the longest run without a drop (wall
hits for the wall), apex error, the observer's error against truth, exposure-to-torque latency,
missed control cycles per 1000 and CPU-s per sim-s per node, with the machine's load (the
1-minute load average before and after) beside them: a real-time result depends on the machine
and on whatever else runs on it, so it is reported, never asserted in a test.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

#: what the analysis needs, and no more: the recorder competes for the CPU with the graph (no
#: images, joint states, measurements or references; latency comes from the commands and the
#: controller's own count on /diagnostics)
RECORDED = ['/sim/ball_truth', '/sim/impacts', '/ball/states', '/joint_torque_cmd',
            '/diagnostics']


def load_average() -> float:
    return os.getloadavg()[0]


def run_realtime(scenario: str, duration: float, bag: Path, seed: int,
                 params: list[str], rt_priority: int = 0) -> int:
    """``juggler run SCENARIO --realtime`` as a subprocess (its own process group of nodes)."""
    cmd = [sys.executable, '-m', 'juggler_bringup.cli', 'run', scenario, '--realtime',
           '--duration', str(duration), '--seed', str(seed), '--record', str(bag),
           '--record-topics', *RECORDED, '--rt-priority', str(rt_priority)]
    for p in params:
        cmd += ['--param', p]
    return subprocess.run(cmd).returncode


def report(bag: Path) -> list[str]:
    from juggler_bringup.bag_analysis import analyze_bag
    from juggler_bringup.bag_analysis.realtime import analyze_realtime, format_realtime
    from juggler_bringup.cli import format_summary
    return [format_summary(analyze_bag(bag)), *format_realtime(analyze_realtime(bag))]


def exp_realtime(args: argparse.Namespace) -> int:
    code = 0
    for scenario in args.scenarios:
        bag = args.out / f'{scenario}-seed{args.seed}'
        if not (args.reuse and bag.is_dir()):
            if bag.exists():
                raise SystemExit(f'{bag} exists: remove it or pass --reuse')
            before = load_average()
            rc = run_realtime(scenario, args.duration, bag, args.seed, args.param,
                              args.rt_priority)
            after = load_average()
            print(f'{scenario}: juggler run --realtime exited {rc}; load average (1 min) '
                  f'{before:.2f} before, {after:.2f} after, {os.cpu_count()} CPUs')
            code = code or rc
        print(f'== {scenario} (real time, {args.duration:g} s, seed {args.seed}, SCHED_FIFO '
              f'priority {args.rt_priority or "none"}): {bag}')
        print('\n'.join(report(bag)))
    return code


def add_parser(add) -> None:
    """Register the experiment with experiments.build_parser's ``add``."""
    p = add('realtime', 'the graph in hardware-like real time: juggling, latency, missed cycles',
            exp_realtime)
    p.add_argument('--scenarios', nargs='+', default=['one_ball'], help='(one_ball)')
    p.add_argument('--duration', type=float, default=240.0, help='seconds per run (240)')
    p.add_argument('--param', action='append', default=[], metavar='NODE.NAME=VALUE')
    p.add_argument('--rt-priority', type=int, default=0, metavar='P',
                   help='nodes under SCHED_FIFO priority P, as juggler run --rt-priority (0: no)')
