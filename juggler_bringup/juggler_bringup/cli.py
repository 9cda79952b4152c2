"""The ``juggler`` command: run scenarios, start single nodes, record, replay, analyse, bench.

    juggler run SCENARIO [--duration S] [--seed N] [--record BAG_DIR [--record-topics T ...]]
                         [--param NODE.NAME=VALUE] [--realtime] [--composed]
                         [--cameras mujoco|drawn] [--driver mujoco|rigid_body] [--respawn]
                         [--hosts SPEC [--only N]]
    juggler node PACKAGE EXECUTABLE [--ros-args ...]
    juggler record BAG_DIR [TOPICS... | --all]
    juggler replay BAG_DIR [--rate R] [--clock] [--topics ...] [--list]
    juggler rerun BAG_DIR --nodes NODE[,NODE...] [--param NODE.NAME=VALUE] [--tolerance X]
                  [--out DIR]
    juggler analyze BAG_DIR [--json] [--plots DIR] [--set-point X,Y,Z] [--video FILE.mp4
                    [--video-fps F] [--video-start S] [--video-duration S] [--video-size WxH]
                    [--robot NAME]]
    juggler repair BAG_DIR
    juggler check-driver [--robot buehgler|wall_arm] [--listen S] [--pair-tolerance S] ...
    juggler bench
    juggler experiment {juggle,setpoints,kicks,bifurcation,observer,wall,realtime,two_ball}
    [options] juggler calibrate {perturb,arm,cameras,restitution} [options]
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

from juggler_bringup import launcher, run_hosts
from juggler_bringup import scenario as scenarios
from juggler_bringup.executables import ExecutableNotFound, executable_path

#: stereo_processor pair_tolerance for the drawn cameras (right exposure 4 ms after the left)
DRAWN_PAIR_TOLERANCE = 0.005

#: --driver NAME -> (package, executable) of the hardware node in place of juggler_sim/sim, and
#: whether it has its own cameras (then no camera node runs)
DRIVERS = {
    'mujoco': ('juggler_sim', 'sim', False),
    'rigid_body': ('juggler_sim', 'rigid_body_driver', True),
}


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _run(args: argparse.Namespace) -> int:
    if args.record_topics and not args.record:
        print('juggler run: --record-topics needs --record BAG_DIR', file=sys.stderr)
        return 2
    try:
        sc = scenarios.load(args.scenario)
        # the lockstep simulator holds at the tick t = duration: every run ends there
        overrides = [] if args.realtime else [f'juggler_sim.end_time={args.duration}']
        overrides += args.param
        if args.seed is not None:
            overrides.append(f'juggler_sim.seed={args.seed}')
        if args.realtime:   # hardware-like: wall-clock stamps, no /clock, no waiting
            overrides += ['/**.lockstep=false', '/**.use_sim_time=false']
        package, executable, own_cameras = DRIVERS[args.driver]
        if own_cameras and args.cameras != 'mujoco':
            raise scenarios.ScenarioError(f'--driver {args.driver} draws its own cameras: '
                                          f'leave --cameras out')
        if own_cameras:
            sc = (sc.with_executable('juggler_sim', package, executable)
                  .without_node('stereo_camera'))
        if args.cameras == 'drawn' or own_cameras:
            # real-camera conventions: Bayer, a distorting lens, free-running stamps
            if not own_cameras:
                sc = sc.with_executable('stereo_camera', 'juggler_sim', 'drawn_camera')
            overrides.insert(0, f'stereo_processor.pair_tolerance={DRAWN_PAIR_TOLERANCE}')
            # the drawn cameras draw the balls only: nothing reads the exposure joint states
            # (nor, with a driver's own cameras, the exposure trigger at all), so the start
            # gate must not wait for a reader of them
            skip = 'sim/exposure/' if own_cameras else 'sim/exposure/joint_states:'
            gate = [g for g in sc.parameter('juggler_sim', 'wait_for_subscribers') or []
                    if not str(g).startswith(skip)]
            overrides.insert(0, f'juggler_sim.wait_for_subscribers={gate!r}')
        sc = sc.with_overrides(overrides)
        if args.record:
            sc = sc.with_recorder(args.record_topics or None)
    except scenarios.ScenarioError as exc:
        print(f'juggler run: {exc}', file=sys.stderr)
        return 2
    env = launcher.isolated_ros_env(args.domain_id)
    try:
        sc, env, hosts, place = run_hosts.placement(args, sc, env)
    except ValueError as exc:
        print(f'juggler run: {exc}', file=sys.stderr)
        return 2
    os.environ.update({k: env[k] for k in run_hosts.DISCOVERY_KEYS if k in env})
    log_dir = Path(args.log_dir) if args.log_dir else launcher.default_log_dir(sc.name)
    print(f'juggler run {sc.name}: {sc.description}')
    print(f'  ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, logs in {log_dir}')

    from juggler_bringup.run_monitor import MonitorThread  # rclpy only when a run starts
    # SIGTERM (a CI timeout, `kill`) stops the graph as Ctrl-C does.
    signal.signal(signal.SIGTERM, _interrupt)
    if args.rt_priority > 0:   # before the monitor's threads: they inherit it
        launcher.supervise_at_rt_priority()
    monitor = MonitorThread()
    graph = launcher.GraphProcesses(sc, log_dir, env, composed=args.composed,
                                    rt_priority=args.rt_priority, place=place)
    dead: list[launcher.NodeProcess] = []
    interrupted = False
    wall0 = time.monotonic()
    try:
        with hosts, graph:
            if args.record:
                graph.add('recorder', recorder_command(
                    Path(args.record), run_custom_data(sc), args.record_topics,
                    end_time=0.0 if args.realtime else args.duration,
                    # real time never goes quiet (nothing holds at an end tick): the bag ends
                    # when the run does, not a drain's 30 s later
                    drain_quiet=0.0 if args.realtime else RECORDER_DRAIN_QUIET_S,
                    use_sim_time=not args.realtime))
            dead = launcher.watch(
                graph, done=lambda: monitor.node.sim_time >= args.duration,
                progress=monitor.node.progress, respawn=args.respawn)
            if args.record and not dead:
                # first the recorder, which takes what is still in flight for stamps up to
                # the end (the graph holds there in lockstep), then the graph
                graph.stop(grace_s=RECORDER_DRAIN_QUIET_S + 30.0, only=('recorder',))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        summary = monitor.node.progress()
        monitor.close()
    wall = time.monotonic() - wall0
    print(f'done after {wall:.1f} s wall: {summary}')
    again = [f'{p.name} {p.respawns}x' for p in graph.processes if p.respawns]
    if again:
        print(f'respawned after dying: {", ".join(again)}', file=sys.stderr)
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


def run_custom_data(sc: scenarios.Scenario) -> dict[str, str]:
    """What the bag should remember about the run: scenario, seed and the apex set point."""
    from juggler_bringup.bag_scenario import scenario_custom_data
    data = {'scenario': sc.name, 'seed': str(sc.parameter('juggler_sim', 'seed', 0)),
            **scenario_custom_data(sc)}   # the nodes and parameters, for `juggler rerun`
    law = next((n.name for n in sc.nodes if n.executable in ('mirror_law',)), None)
    if law is not None:
        x, y = sc.parameter(law, 'apex_position', [0.0, 0.45])
        data['apex_set_point'] = f'{x},{y},{sc.parameter(law, "apex_height", 0.6)}'
        second = sc.parameter(law, 'second_apex_position', [0.0])
        if len(second) == 2:   # the two-juggle: each ball's own set point (two_ball_analysis)
            z = sc.parameter(law, 'apex_height', 0.6)
            data['apex_set_points'] = f'{x},{y},{z};{second[0]},{second[1]},{z}'
    wall = next((n.name for n in sc.nodes if n.executable == 'wall_law'), None)
    if wall is not None:
        # the height loop's set point (a lone height) and the hit-point target (x_bd, y_bd)
        data['apex_set_point'] = str(sc.parameter(wall, 'apex_height', 0.8))
        data["wall_target"] = (
            f"{sc.parameter(wall, 'x_bd', 0.65)},{sc.parameter(wall, 'y_bd', -0.25)}"
        )
    return data


#: the recorder of a run stops once no message came for this long after the run's end
RECORDER_DRAIN_QUIET_S = 1.0


def recorder_command(bag_dir: Path, custom_data: dict[str, str],
                     topics: list[str] | None = None, end_time: float = 0.0,
                     drain_quiet: float = 0.0, use_sim_time: bool = True) -> list[str]:
    """The recorder of a run: every topic, or only ``topics`` when given.

    ``end_time`` (s, 0: none): nothing stamped later is written; ``drain_quiet`` (s): on stop,
    record on until no message came for this long. ``use_sim_time``: false in real time.
    """
    quoted = (f'{k}={v}'.replace("'", "''") for k, v in custom_data.items())
    custom = '[' + ', '.join(f"'{q}'" for q in quoted) + ']'   # YAML single-quoted strings
    selection = (['-p', 'all:=false', '-p', 'topics:=[' + ', '.join(f"'{t}'" for t in topics)
                  + ']'] if topics else ['-p', 'all:=true'])
    return [str(executable_path('juggler_bringup', 'recorder')), '--ros-args',
            '-p', f'bag_dir:={bag_dir}', *selection,
            '-p', f'use_sim_time:={str(use_sim_time).lower()}',
            '-p', f'custom_data:={custom}', '-p', f'end_time:={float(end_time)}',
            '-p', f'drain_quiet:={float(drain_quiet)}']


def _record(args: argparse.Namespace) -> int:
    os.environ.update({k: v for k, v in launcher.isolated_ros_env(args.domain_id).items()
                       if k.startswith(('ROS_', 'FASTRTPS'))} if args.domain_id else {})
    params = ['-p', f'bag_dir:={args.bag_dir}', '-p', f'all:={str(not args.topics).lower()}',
              '-p', f'use_sim_time:={str(args.use_sim_time).lower()}']
    if args.topics:
        params += ['-p', 'topics:=[' + ', '.join(f"'{t}'" for t in args.topics) + ']']
    exe = executable_path('juggler_bringup', 'recorder')
    os.execv(str(exe), [str(exe), '--ros-args', *params])
    return 0  # not reached


def _replay(args: argparse.Namespace) -> int:
    from juggler_bringup.bag_reader import BagReader, BagReaderError
    try:
        with BagReader(args.bag_dir) as reader:
            available = {name: info.type for name, info in reader.topics.items()}
    except (BagReaderError, FileNotFoundError) as exc:
        print(f'juggler replay: {exc}', file=sys.stderr)
        return 2
    listing = '\n'.join(f'  {name}  [{kind}]' for name, kind in sorted(available.items()))
    unknown = sorted(set(args.topics or []) - set(available))
    if unknown:
        print(f'juggler replay: {", ".join(unknown)} not in {args.bag_dir}; its topics are:\n'
              f'{listing}', file=sys.stderr)
        return 2
    if args.list:
        print(listing)
        return 0
    exe = executable_path('juggler_bringup', 'player')
    argv = [str(exe), args.bag_dir, '--rate', str(args.rate)]
    if args.clock:
        argv.append('--clock')
    if args.topics:
        argv += ['--topics', *args.topics]
    os.execv(str(exe), argv)
    return 0  # not reached


def format_summary(run) -> str:
    """A person's summary of a RunAnalysis."""
    lines = [f'bag {run.bag}: {run.t_end - run.t_start:.2f} s of sim time']
    if run.apex_set_point is not None:
        x, y, z = run.apex_set_point
        lines.append(f'apex set point: height {z:.3f} m' if x != x else   # NaN: height only
                     f'apex set point: ({x:.3f}, {y:.3f}) m, height {z:.3f} m')
    for ball_id, b in sorted(run.balls.items()):
        lines.append(f'ball {ball_id}: {b.strikes} strikes, {b.wall_hits} wall hits, '
                     f'{b.drops} drops, longest run without a drop {b.longest_run}')
        if b.apex_height_mean is not None:
            text = (f'  apex height {b.apex_height_mean:.4f} m mean, {b.apex_height_std:.4f} m '
                    f'std over {len(b.apexes)} flights')
            if b.apex_height_rms_error is not None:
                text += f', RMS error to set point {b.apex_height_rms_error * 100:.2f} cm'
            lines.append(text)
            heights = ', '.join(f'{a.position[2]:.3f}' for a in b.apexes[:12])
            more = ', ...' if len(b.apexes) > 12 else ''
            lines.append(f'  apex heights (m): {heights}{more}')
        if b.apex_horizontal_rms_error is not None:
            lines.append(f'  apex horizontal RMS error {b.apex_horizontal_rms_error * 100:.2f} cm')
        if b.wall is not None:
            from juggler_bringup.bag_analysis import format_wall
            lines.extend(format_wall(b.wall))
    for o in run.observer:
        lines.append(f'observer track {o.track_id} vs ball {o.truth_id}: position RMS '
                     f'{o.position_rms * 1000:.2f} mm, velocity RMS {o.velocity_rms * 100:.2f} '
                     f'cm/s over {o.samples} states')
        if o.in_flight_position_rms is not None:
            lines.append(f'  in flight: position RMS {o.in_flight_position_rms * 1000:.2f} mm, '
                         f'velocity RMS {o.in_flight_velocity_rms * 100:.2f} cm/s '
                         f'({o.in_flight_samples} states)')
        if o.post_impact_velocity_rms:
            rms = ', '.join(f'{v * 100:.1f}' for v in o.post_impact_velocity_rms)
            worst = ', '.join(f'{v * 100:.1f}' for v in o.post_impact_velocity_max)
            lines.append(f'  after {o.impacts_evaluated} impacts, velocity error once 1..'
                         f'{len(o.post_impact_velocity_rms)} frames are in: RMS {rms} cm/s; '
                         f'max {worst} cm/s')
    return '\n'.join(lines)


def _analyze(args: argparse.Namespace) -> int:
    from juggler_bringup.bag_analysis import analyze_bag
    from juggler_bringup.bag_analysis.realtime import analyze_realtime, format_realtime
    run = analyze_bag(args.bag_dir, apex_set_point=args.set_point)
    timing = analyze_realtime(args.bag_dir)
    if args.json:
        import json
        print(json.dumps({**json.loads(run.to_json()), 'timing': timing.to_dict()}))
    else:
        print('\n'.join([format_summary(run), *format_realtime(timing)]))
    two = None
    if sum(1 for b in run.balls.values() if b.strikes) >= 2:   # a two-juggle: per ball and the pair
        from juggler_bringup.two_ball_analysis import analyze_two_ball, format_two_ball
        two = analyze_two_ball(args.bag_dir)
        if not args.json:
            print(format_two_ball(two))
    if args.plots:
        from juggler_bringup.bag_plots import write_plots
        for path in write_plots(run, args.plots):
            print(f'wrote {path}')
        if two is not None:
            from juggler_bringup.two_ball_analysis import write_two_ball_plots
            for path in write_two_ball_plots(two, args.plots):
                print(f'wrote {path}')
    if args.video:
        from juggler_bringup.bag_video import VideoError, render_bag_video
        try:
            width, height = (int(v) for v in args.video_size.lower().split('x'))
        except ValueError:
            print(f'juggler analyze: --video-size {args.video_size!r}: expected WxH, for '
                  f'example 1280x720', file=sys.stderr)
            return 2
        try:
            render_bag_video(args.bag_dir, args.video, fps=args.video_fps,
                             start=args.video_start, duration=args.video_duration,
                             width=width, height=height, robot=args.robot,
                             progress=lambda line: print(line, file=sys.stderr, flush=True))
        except VideoError as exc:
            print(f'juggler analyze --video: {exc}', file=sys.stderr)
            return 2
    return 0


def _repair(args: argparse.Namespace) -> int:
    from juggler_bringup.bag_repair import repair_bag
    print(repair_bag(args.bag_dir).summary())
    return 0


def _bench(args: argparse.Namespace) -> int:
    from juggler_bringup import graph_bench
    from juggler_sim import bench
    from juggler_vision import bench as vision_bench
    bench.main(['--repeats', str(args.repeats)])
    print('camera processing and observer (medians, microseconds per call):')
    vision_bench.main([])
    extra = (
        ["--graph", args.graph, "--graph-seconds", str(args.graph_seconds)] if args.graph else []
    )
    return graph_bench.main(['--repeats', str(args.repeats), *extra])


def _check_driver(args: argparse.Namespace) -> int:
    from juggler_bringup.driver_check import Limits, table
    from juggler_bringup.driver_check_node import check_driver
    if args.domain_id is not None:
        env = launcher.isolated_ros_env(args.domain_id)
        os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    limits = Limits(min_joint_rate=args.min_joint_rate, min_camera_rate=args.min_camera_rate,
                    pair_tolerance=args.pair_tolerance, command_timeout=args.command_timeout,
                    hold_tolerance=args.hold_tolerance, max_joint_jitter=args.max_jitter)
    print(f'juggler check-driver: {args.robot} on ROS_DOMAIN_ID='
          f'{os.environ.get("ROS_DOMAIN_ID", "0")}, holding for {args.listen:g} s', flush=True)
    checks = check_driver(args.robot, limits, args.listen, args.left_namespace,
                          args.right_namespace)
    print(table(checks))
    failed = [c for c in checks if not c.passed]
    print(f'{len(checks) - len(failed)} of {len(checks)} checks passed')
    return 1 if failed else 0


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
    run.add_argument('--record-topics', nargs='+', metavar='TOPIC',
                     help='with --record: only these topics (e.g. leave out the images)')
    run.add_argument('--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                     help='parameter override (repeatable); NODE may be /** for all')
    run.add_argument('--realtime', action='store_true',
                     help='hardware-like real time: wall-clock stamps, no /clock, missed '
                          'cycles skipped (--duration counts the simulator\'s seconds)')
    run.add_argument('--composed', action='store_true', help='all nodes in one process')
    run.add_argument('--rt-priority', type=int, default=0, metavar='P',
                     help='run the nodes under SCHED_FIFO priority P (1-99), as a hardware '
                          'driver on a real-time kernel (needs CAP_SYS_NICE; the kernel\'s RT '
                          'throttling leaves other processes 5%% of each core)')
    run.add_argument('--cameras', choices=['mujoco', 'drawn'], default='mujoco',
                     help='mujoco: the MuJoCo render (mono8, synchronized, ideal lens); drawn: '
                          'juggler_sim drawn_camera (bayer_rggb8, plumb_bob lens, right camera '
                          '4 ms late, each image the truth of its own exposure)')
    run.add_argument('--driver', choices=sorted(DRIVERS), default='mujoco',
                     help='the hardware: mujoco (juggler_sim/sim, the MuJoCo world, and a camera '
                          'node); rigid_body (juggler_sim/rigid_body_driver: the arm\'s '
                          'rigid-body dynamics from its parameter file, eq. (3) impacts, its own '
                          'free-running drawn cameras, no MuJoCo)')
    run.add_argument('--domain-id', type=int, help='ROS_DOMAIN_ID (default: picked per run)')
    run.add_argument('--log-dir', help='where node logs and the params file go')
    run.add_argument('--hosts', metavar='"A,B;C,D;..."',
                     help='node groups on separate hosts (network namespaces of the run)')
    run.add_argument('--respawn', action='store_true',
                     help='start a node that died again (the recorder excepted; at most '
                          f'{launcher.MAX_RESPAWNS} times per node) instead of stopping the run')
    run.add_argument('--only', type=int, metavar='GROUP',
                     help='with --hosts: start only host GROUP (1-based), on this machine')

    node = sub.add_parser('node', help='start one node as `ros2 run` would')
    node.add_argument('package')
    node.add_argument('executable')

    record = sub.add_parser('record', help='record topics to a rosbag2 MCAP bag')
    record.add_argument('bag_dir')
    record.add_argument('topics', nargs='*', help='topics (default: all)')
    record.add_argument('--all', action='store_true', help='every topic (the default)')
    record.add_argument('--use-sim-time', action='store_true', help='stamp with /clock')
    record.add_argument('--domain-id', type=int, help='ROS_DOMAIN_ID to record from')

    replay = sub.add_parser(
        'replay', help='republish a bag with its original timing',
        description='Republish the recorded CDR bytes in receive order, spaced as recorded, '
                    'each topic with the QoS it was offered with. --topics picks some of the '
                    'bag\'s topics (--list prints them with their types); a topic the bag does '
                    'not have is an error that lists the ones it has. To test nodes against a '
                    'bag in lockstep, use `juggler rerun`.')
    replay.add_argument('bag_dir')
    replay.add_argument('--rate', type=float, default=1.0, help='speed factor (2: twice as fast)')
    replay.add_argument('--clock', action='store_true',
                        help='publish /clock from bag time (instead of the recorded /clock)')
    replay.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='only these topics (default: all), e.g. /joint_states /ball/states')
    replay.add_argument('--list', action='store_true', help='print the bag\'s topics and exit')

    rerun = sub.add_parser(
        "rerun",
        help="rerun nodes on a bag's inputs and compare their "
        "outputs with the bag (a test bench; what-if with --param)",
    )
    from juggler_bringup.rerun import build_parser as rerun_parser
    rerun_parser(rerun)

    analyze = sub.add_parser('analyze', help='impacts, apexes, observer error of a run')
    analyze.add_argument('bag_dir')
    analyze.add_argument('--json', action='store_true', help='machine-readable output')
    analyze.add_argument('--plots', metavar='DIR', help='write PNG plots here')
    analyze.add_argument('--set-point', help='apex set point X,Y,Z (default: from the bag)')
    analyze.add_argument('--video', metavar='FILE',
                         help='render the run (joint states + ball truth) to this MP4')
    analyze.add_argument('--video-fps', type=float, default=30.0,
                         help='frames per sim second, played in real time (default 30)')
    analyze.add_argument('--video-start', type=float, default=0.0, metavar='S',
                         help='sim seconds into the run where the video starts')
    analyze.add_argument('--video-duration', type=float, metavar='S',
                         help='sim seconds of video (default: to the end)')
    analyze.add_argument('--video-size', default='960x540', metavar='WxH',
                         help='frame size (default 960x540)')
    analyze.add_argument('--robot', choices=['buehgler', 'wall_arm'],
                         help='the arm to draw, when the bag cannot tell')

    repair = sub.add_parser('repair', help='rebuild a bag cut short by a crash')
    repair.add_argument('bag_dir')

    bench = sub.add_parser('bench', help='physics, rendering, sim node and graph speed')
    bench.add_argument('--repeats', type=int, default=3)
    bench.add_argument('--graph', default='', help='also time this scenario, e.g. one_ball')
    bench.add_argument('--graph-seconds', type=float, default=10.0)

    check = sub.add_parser('check-driver', help='check a running driver against the hardware '
                           'contract (run it alone, in real time)')
    check.add_argument('--robot', choices=['buehgler', 'wall_arm'], default='buehgler')
    check.add_argument('--listen', type=float, default=3.0, metavar='S',
                       help='seconds of hold and recording (default 3)')
    check.add_argument('--pair-tolerance', type=float, default=0.0, metavar='S',
                       help='largest left/right stamp offset accepted (stereo_processor '
                            'pair_tolerance; default 0: identical stamps)')
    check.add_argument('--command-timeout', type=float, default=0.02, metavar='S',
                       help='a stale command must give zero effort within this (default 0.02)')
    check.add_argument('--min-joint-rate', type=float, default=200.0, metavar='HZ')
    check.add_argument('--min-camera-rate', type=float, default=30.0, metavar='HZ')
    check.add_argument('--max-jitter', type=float, default=0.5, metavar='F',
                       help='p99 |period - median| / median of joint_states (default 0.5)')
    check.add_argument('--hold-tolerance', type=float, default=0.05, metavar='RAD')
    check.add_argument('--left-namespace', default='stereo/left')
    check.add_argument('--right-namespace', default='stereo/right')
    check.add_argument('--domain-id', type=int, help='ROS_DOMAIN_ID of the driver')

    experiment = sub.add_parser('experiment', add_help=False,
                                help='the issue\'s experiments through the graph (see '
                                     'juggler experiment --help)')
    experiment.add_argument('rest', nargs=argparse.REMAINDER)
    calibrate = sub.add_parser('calibrate', add_help=False,
                               help='arm dynamics, camera pose, restitution from data (see '
                                    'juggler calibrate --help)')
    calibrate.add_argument('rest', nargs=argparse.REMAINDER)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    if argv[:1] == ['node']:
        # Everything after PACKAGE EXECUTABLE goes to the node untouched (--ros-args ...).
        args = parser.parse_args(argv[:3])
        return _node(args, argv[3:])
    if argv[:1] == ['experiment']:
        # Everything after ``experiment`` is the experiment's own command line.
        from juggler_bringup import experiments
        return experiments.main(argv[1:])
    if argv[:1] == ['calibrate']:
        from juggler_bringup import calibrate
        return calibrate.main(argv[1:])
    args = parser.parse_args(argv)
    from juggler_bringup.rerun import run_cli as _rerun
    handlers = {'run': _run, 'record': _record, 'replay': _replay, 'analyze': _analyze,
                'repair': _repair, 'bench': _bench, 'check-driver': _check_driver,
                'rerun': _rerun}
    if args.command in handlers:
        return handlers[args.command](args)
    parser.error(f'unknown command {args.command}')
    return 2


if __name__ == '__main__':
    sys.exit(main())
