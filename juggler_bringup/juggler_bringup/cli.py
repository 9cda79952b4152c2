"""The ``juggler`` command: run scenarios, start single nodes, record, replay, analyse, bench.

    juggler run SCENARIO [--duration S] [--seed N] [--record BAG_DIR] [--param NODE.NAME=VALUE]
                         [--realtime] [--composed]
    juggler node PACKAGE EXECUTABLE [--ros-args ...]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from juggler_bringup import launcher, scenario as scenarios
from juggler_bringup.executables import ExecutableNotFound, executable_path


def _run(args: argparse.Namespace) -> int:
    try:
        sc = scenarios.load(args.scenario)
        overrides = list(args.param)
        if args.seed is not None:
            overrides.append(f'juggler_sim.seed={args.seed}')
        if args.realtime:
            overrides.append('/**.lockstep=false')
        sc = sc.with_overrides(overrides)
    except scenarios.ScenarioError as exc:
        print(f'juggler run: {exc}', file=sys.stderr)
        return 2
    env = launcher.isolated_ros_env(args.domain_id)
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    log_dir = Path(args.log_dir) if args.log_dir else launcher.default_log_dir(sc.name)
    print(f'juggler run {sc.name}: {sc.description}')
    print(f'  ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, logs in {log_dir}')

    from juggler_bringup.run_monitor import MonitorThread  # rclpy only when a run starts
    monitor = MonitorThread()
    graph = launcher.GraphProcesses(sc, log_dir, env, composed=args.composed)
    dead: list[launcher.NodeProcess] = []
    interrupted = False
    wall0 = time.monotonic()
    try:
        with graph:
            if args.record:
                graph.add('recorder', recorder_command(Path(args.record)))
            dead = launcher.watch(
                graph, done=lambda: monitor.node.sim_time >= args.duration,
                progress=monitor.node.progress)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        summary = monitor.node.progress()
        monitor.close()
    wall = time.monotonic() - wall0
    print(f'done after {wall:.1f} s wall: {summary}')
    if dead:
        for p in dead:
            print(f'node {p.name} died (exit code {p.process.returncode}); last lines of '
                  f'{p.log_path}:\n{p.tail()}', file=sys.stderr)
        print('juggler run: stopped the graph because a node died', file=sys.stderr)
        return 1
    if interrupted:
        return 130
    if args.record:
        print(f'recorded to {args.record}; analyse with: juggler analyze {args.record}')
    return 0


def recorder_command(bag_dir: Path) -> list[str]:
    return [str(executable_path('juggler_bringup', 'recorder')), '--ros-args',
            '-p', f'bag_dir:={bag_dir}', '-p', 'all:=true', '-p', 'use_sim_time:=true']


def _node(args: argparse.Namespace, rest: list[str]) -> int:
    try:
        path = executable_path(args.package, args.executable)
    except ExecutableNotFound as exc:
        print(f'juggler node: {exc}', file=sys.stderr)
        return 2
    os.execv(str(path), [str(path), *rest])
    return 0  # not reached


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='juggler', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest='command', required=True)

    run = sub.add_parser('run', help='start a scenario graph')
    run.add_argument('scenario', help=f'one of {scenarios.available()} or a YAML path')
    run.add_argument('--duration', type=float, default=20.0, help='sim seconds (default 20)')
    run.add_argument('--seed', type=int, help='simulator seed')
    run.add_argument('--record', metavar='BAG_DIR', help='record every topic to this bag')
    run.add_argument('--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                     help='parameter override (repeatable); NODE may be /** for all')
    run.add_argument('--realtime', action='store_true', help='pace to the wall clock')
    run.add_argument('--composed', action='store_true', help='all nodes in one process')
    run.add_argument('--domain-id', type=int, help='ROS_DOMAIN_ID (default: picked per run)')
    run.add_argument('--log-dir', help='where node logs and the params file go')

    node = sub.add_parser('node', help='start one node as `ros2 run` would')
    node.add_argument('package')
    node.add_argument('executable')
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    if argv[:1] == ['node']:
        # Everything after PACKAGE EXECUTABLE goes to the node untouched (--ros-args ...).
        args = parser.parse_args(argv[:3])
        return _node(args, argv[3:])
    args = parser.parse_args(argv)
    if args.command == 'run':
        return _run(args)
    parser.error(f'unknown command {args.command}')
    return 2


if __name__ == '__main__':
    sys.exit(main())
