"""The issue's experiments, each through the real graph in lockstep: numbers printed, PNGs written.

    python -m juggler_bringup.experiments EXPERIMENT [options]     (or: juggler experiment ...)

    juggle      [--impacts N] [--seed S]   one long juggle from a drop at a random annulus point
    setpoints   [--impacts N]              apex errors over set points; a set-point change mid-run
    kicks       [--trials N]               0.3 m/s horizontal kicks while rising; recovered/total
    bifurcation [--values K1 ...]          kappa1 sweep: apex levels, Fig. 4 diagram, return maps
    observer    [--duration S] [--param N.P=V]  observer errors; then 10 % dropped frames: tracks kept?
    wall        [--hits N] [--seed S]      wall juggling (``wall`` scenario): N wall hits in a row?

Every run is the ``one_ball`` scenario's six processes (launcher.GraphProcesses) in their own
ROS domain, plus the recorder on the non-image topics and this process's probe node (sim time,
impacts, truth for timing kicks, the simulator's services and the mirror law's parameter
service). Ground truth is read only here and in the bag; no control node sees it. The numbers
come from the bag (bag_analysis); this module is orchestration. Seeds: ``--seed`` sets the
simulator's and the camera's seed, and every random choice here (drop point, kick directions).

Set points are world z of the ball centre at the apex; the impact plane (ball centre at impact on
a level paddle) is z = 0.07. A new set point means a drop at rest from the apex point, with the
paddle level under it (initial_joint_positions from the inverse kinematics).
"""

from __future__ import annotations

import argparse
import math
import os
import random
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import rclpy
from juggler_interfaces import qos, topics
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateArray, ImpactEvent
from juggler_msgs.srv import PerturbBall, ResetBalls
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter

from juggler_bringup import launcher, scenario as scenarios
from juggler_bringup.bag_analysis import (
    STRIKERS, Apex, RunAnalysis, analyze_bag, apex_errors, apex_stats, count_drops,
    apex_levels, flights_after, kick_outcome, orbit_period, settling_index, struck_apexes)
from juggler_bringup.run_monitor import MonitorThread

SCENARIO = 'one_ball'
#: world z of the ball centre at impact on a level paddle (surface z = 0.05 + ball radius)
IMPACT_PLANE_Z = 0.07
#: horizontal radii (m) of apex points used here: the paddle (s2 in [0.25, 0.65] m along its
#: axis, 0.12 m shoulder offset) meets a vertical ball there with >= 7 cm to spare
ANNULUS = (0.35, 0.55)
#: what the bags keep: everything the analysis reads, no images
RECORD_TOPICS = ('/sim/ball_truth', '/sim/impacts', '/ball/states', '/ball/measurements')
#: the wall experiment's bags add the arm (the Fig. 8 racket trace) and the law's reference
WALL_RECORD_TOPICS = (*RECORD_TOPICS, '/joint_states', '/joint_reference')
SKIP_IMPACTS = 10


class ExperimentError(RuntimeError):
    """A run that could not be carried out (a node died, a service did not answer)."""


class RunStalled(ExperimentError):
    """Lockstep made no progress (a message the chain waits for never came)."""


# -- set points -----------------------------------------------------------------------------
@dataclass(frozen=True)
class SetPoint:
    """Apex set point: (x, y) in the annulus and world z of the ball centre (m)."""

    x: float
    y: float
    z: float

    @property
    def xyz(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)

    @property
    def above_plane(self) -> float:
        return self.z - IMPACT_PLANE_Z

    def label(self) -> str:
        return f'({self.x:+.2f}, {self.y:+.2f}) h {self.above_plane:.2f}'

    def law_overrides(self) -> list[str]:
        return [f'mirror_law.apex_height={self.z}', f'mirror_law.apex_position=[{self.x}, {self.y}]']

    def drop_overrides(self) -> list[str]:
        """Ball at rest at the apex point; paddle level under it (the law's ready pose)."""
        q = ready_pose(self.x, self.y)
        return [f'juggler_sim.initial_balls=[{self.x}, {self.y}, {self.z}, 0.0, 0.0, 0.0]',
                f'juggler_sim.initial_joint_positions=[{q[0]}, {q[1]}, {q[2]}]']


DEFAULT_SET_POINT = SetPoint(0.0, 0.45, 0.62)


def ready_pose(x: float, y: float) -> list[float]:
    """Joint positions of the level paddle whose surface is under (x, y)."""
    from juggler_control.buehgler_kinematics import inverse_kinematics, load_arm_datasheet
    geometry = load_arm_datasheet(None).geometry
    q1, q2, _ = inverse_kinematics(np.array([x, y, geometry.dg]), 0.0, geometry)
    return [float(q1), float(q2), 0.0]


def random_annulus_point(rng: np.random.Generator) -> tuple[float, float]:
    """Uniform over the area of the annulus ANNULUS (any azimuth)."""
    r = math.sqrt(rng.uniform(ANNULUS[0] ** 2, ANNULUS[1] ** 2))
    azimuth = rng.uniform(-math.pi, math.pi)
    return r * math.cos(azimuth), r * math.sin(azimuth)


# -- the probe: this process's node in the run's domain -------------------------------------
#: a kick fires when the rising ball has climbed half its flight (vz = vz0 / sqrt 2)
KICK_RISE_FRACTION = 1.0 / math.sqrt(2.0)
#: the node whose set point the set-point experiment changes
LAW_NODE = '/mirror_law'


class ExperimentProbe(Node):
    """Counts impacts, times kicks from /sim/ball_truth, calls the simulator's and the law's
    services. Truth is read here only to time the experiment, never sent to control."""

    def __init__(self, context: rclpy.Context, respawn_on_drop: bool) -> None:
        super().__init__('juggler_experiment', context=context)
        self.respawn_on_drop = respawn_on_drop
        self.strikes = self.drops = 0
        self.kick_times: list[float] = []
        self._last_body: str | None = None
        self._rise_speed: float | None = None   # vz after the last paddle impact
        self._kick: tuple[float, float, float] | None = None
        self.create_subscription(ImpactEvent, topics.SIM_IMPACTS, self._on_impact, qos.EVENTS)
        self.create_subscription(BallStateArray, topics.SIM_BALL_TRUTH, self._on_truth,
                                 qos.SENSOR)
        self.perturb = self.create_client(PerturbBall, topics.SIM_PERTURB_BALL)
        self.reset = self.create_client(ResetBalls, topics.SIM_RESET_BALLS)
        self.law_parameters = self.create_client(SetParameters, f'{LAW_NODE}/set_parameters')

    @property
    def kick_pending(self) -> bool:
        return self._kick is not None

    def arm_kick(self, delta_velocity: tuple[float, float, float]) -> None:
        """Kick ball 0 by ``delta_velocity`` (m/s) when it is next halfway up a struck flight."""
        if not self.perturb.wait_for_service(timeout_sec=30.0):
            raise ExperimentError(f'no service {topics.SIM_PERTURB_BALL}')
        self._kick = delta_velocity

    def _on_impact(self, msg: ImpactEvent) -> None:
        if msg.ball_id != 0:
            return
        if msg.body in STRIKERS:
            self.strikes += 1
            self._rise_speed = float(msg.ball_velocity_after.z)
        elif msg.body == 'floor' and self._last_body != 'floor':
            self.drops += 1
            self._rise_speed = None
            if self.respawn_on_drop:
                self.reset.call_async(ResetBalls.Request(respawn=True))
        self._last_body = msg.body

    def _on_truth(self, msg: BallStateArray) -> None:
        if self._kick is None or not self._rise_speed:
            return
        ball = next((b for b in msg.balls if b.id == 0), None)
        if ball is None or not 0.0 < ball.velocity.z <= KICK_RISE_FRACTION * self._rise_speed:
            return
        request = PerturbBall.Request(id=0)
        request.delta_velocity.x, request.delta_velocity.y, request.delta_velocity.z = self._kick
        self.perturb.call_async(request)
        self.kick_times.append(to_ns(msg.header.stamp) * 1e-9)
        self._kick = None

    def set_parameters(self, values: dict[str, object], timeout_s: float = 60.0) -> str:
        """Set parameters of LAW_NODE through its parameter service; returns what it said."""
        if not self.law_parameters.wait_for_service(timeout_sec=30.0):
            raise ExperimentError(f'no service {LAW_NODE}/set_parameters')
        request = SetParameters.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        future = self.law_parameters.call_async(request)
        deadline = time.monotonic() + timeout_s
        while not future.done():
            if time.monotonic() > deadline:
                raise ExperimentError(f'{LAW_NODE}/set_parameters did not answer in {timeout_s} s')
            time.sleep(0.01)
        results = future.result().results
        if not all(r.successful for r in results):
            raise ExperimentError(f'{LAW_NODE} refused {values}: '
                                  f'{[r.reason for r in results]}')
        return 'accepted'


class ProbeThread(MonitorThread):
    """The launcher's run monitor (sim time, progress) with the probe on the same executor."""

    def __init__(self, respawn_on_drop: bool = False) -> None:
        super().__init__()
        # rclpy.init took SIGINT over (it would only shut the context down): give Ctrl-C back
        # to Python so the graph is stopped by the ``with`` blocks.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        self.probe = ExperimentProbe(self._context, respawn_on_drop)
        self._executor.add_node(self.probe)
        self._closed = False

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        super().close()
        self.probe.destroy_node()


# -- one run of the graph -------------------------------------------------------------------
#: Fast DDS ports of domain d: 7400 + 250 d + 0..249. Domains 215..232 lie above Linux's
#: ephemeral ports (32768..60999) and above the 1..100 that ``isolated_ros_env`` and the tests
#: pick by pid or at random, so runs here never meet theirs.
EXPERIMENT_DOMAINS = range(215, 233)
"""Above Linux's ephemeral UDP ports and outside the 1-100 that `juggler run` and the tests use."""


def free_domain_id() -> int:
    return launcher.free_domain_id(EXPERIMENT_DOMAINS)


def seed_overrides(seed: int) -> list[str]:
    return [f'juggler_sim.seed={seed}', f'stereo_camera.seed={seed}']


#: the start gate also awaits this process's probe (sim/ball_truth, sim/impacts) and the
#: launcher's run monitor (sim/impacts), else the bag and the scores miss the drop
PROBE_SUBSCRIBERS = {'sim/ball_truth': 1, 'sim/impacts': 2}
#: wall seconds without sim progress after which a run counts as stalled
STALL_S = 90.0


def recording_command(bag: Path, sc: scenarios.Scenario,
                      record_topics: Sequence[str] = RECORD_TOPICS) -> list[str]:
    """cli's recorder command, narrowed to ``record_topics``."""
    from juggler_bringup.cli import recorder_command, run_custom_data
    return recorder_command(bag, run_custom_data(sc), list(record_topics))


@dataclass
class RunResult:
    name: str
    bag: Path
    sim_time: float
    wall_time: float
    analysis: RunAnalysis
    probe_kicks: list[float] = field(default_factory=list)

    @property
    def ball(self):
        return self.analysis.balls.get(0)


class GraphRun:
    """One scenario graph + recorder + probe; a context manager that always stops them.

    ``until(done)`` blocks (printing progress) until ``done(probe)`` or a time limit.
    """

    def __init__(self, name: str, overrides: Sequence[str], out_dir: Path,
                 respawn_on_drop: bool = False, scenario: str = SCENARIO,
                 record_topics: Sequence[str] = RECORD_TOPICS) -> None:
        self.name = name
        self.scenario = scenarios.load(scenario).with_overrides(list(overrides)).with_recorder(
            record_topics).with_start_gate(PROBE_SUBSCRIBERS)
        self.record_topics = tuple(record_topics)
        self.bag = out_dir / 'bags' / name
        self.log_dir = out_dir / 'logs' / name
        self.respawn_on_drop = respawn_on_drop
        self._wall0 = 0.0

    def __enter__(self) -> 'GraphRun':
        shutil.rmtree(self.bag, ignore_errors=True)
        self.bag.parent.mkdir(parents=True, exist_ok=True)
        env = launcher.isolated_ros_env(free_domain_id())
        os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
        self.monitor = ProbeThread(respawn_on_drop=self.respawn_on_drop)
        self.graph = launcher.GraphProcesses(self.scenario, self.log_dir, env)
        try:
            self.graph.__enter__()
            self.graph.add('recorder', recording_command(self.bag, self.scenario,
                                                         self.record_topics))
        except BaseException:
            self.graph.stop()
            self.monitor.close()
            raise
        self._wall0 = time.monotonic()
        print(f'[{self.name}] started (ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, logs in '
              f'{self.log_dir})', flush=True)
        return self

    def __exit__(self, *exc: object) -> None:
        self.graph.stop()
        self.monitor.close()

    @property
    def probe(self):
        return self.monitor.probe

    def progress(self) -> str:
        p = self.probe
        return (f'[{self.name}] sim {self.monitor.node.sim_time:7.1f} s | wall '
                f'{time.monotonic() - self._wall0:6.0f} s | RTF '
                f'{self.monitor.node.real_time_factor():4.2f} | strikes {p.strikes} | '
                f'drops {p.drops}')

    def until(self, done: Callable[[], bool], max_sim: float | None = None,
              max_wall: float | None = None, period_s: float = 15.0) -> bool:
        """Run until ``done()``; False if a time limit came first. A dead node raises."""
        deadline = time.monotonic() + max_wall if max_wall else math.inf
        limited = {'hit': False}
        last = {'sim': -1.0, 'wall': time.monotonic()}

        def finished() -> bool:
            if done():
                return True
            now, sim = time.monotonic(), self.monitor.node.sim_time
            if sim != last['sim']:
                last['sim'], last['wall'] = sim, now
            elif now - last['wall'] > STALL_S:
                raise RunStalled(f'[{self.name}] no sim progress for {STALL_S:.0f} s wall at '
                                 f'sim {sim:.3f} s; logs in {self.log_dir}')
            if (max_sim is not None and self.monitor.node.sim_time >= max_sim) or \
                    time.monotonic() >= deadline:
                limited['hit'] = True
                return True
            return False

        dead = launcher.watch(self.graph, done=finished, progress=self.progress, period_s=period_s)
        if dead:
            p = dead[0]
            raise ExperimentError(f'[{self.name}] node {p.name} died (exit code '
                                  f'{p.process.returncode}); last lines of {p.log_path}:\n'
                                  f'{p.tail()}')
        return not limited['hit']

    def finish(self, set_point: SetPoint | None) -> RunResult:
        """Stop the graph, close the bag and analyse it."""
        sim_time = self.monitor.node.sim_time
        wall = time.monotonic() - self._wall0
        kicks = list(self.probe.kick_times)
        print(self.progress(), flush=True)
        self.__exit__()
        _ensure_closed(self.bag)
        analysis = analyze_bag(self.bag, apex_set_point=set_point.xyz if set_point else None)
        return RunResult(self.name, self.bag, sim_time, wall, analysis, kicks)


def _ensure_closed(bag: Path) -> None:
    """A recorder killed before it finished leaves a bag without metadata: repair it."""
    from juggler_bringup.bag_metadata import METADATA_FILE
    if not (bag / METADATA_FILE).is_file():
        from juggler_bringup.bag_repair import repair_bag
        print(repair_bag(bag))


def juggle_run(name: str, set_point: SetPoint, out_dir: Path, seed: int, strikes: int,
               extra: Sequence[str] = (), max_sim: float | None = None,
               stop_on_drop: bool = True, max_wall: float | None = None,
               reuse: bool = False) -> RunResult:
    """Drop at the set point and juggle until ``strikes`` paddle impacts (or a drop).

    ``reuse``: analyse the bag an earlier run of this name left instead of running again.
    """
    from juggler_bringup.bag_metadata import METADATA_FILE
    bag = out_dir / 'bags' / name
    if reuse and (bag / METADATA_FILE).is_file():
        print(f'[{name}] reusing {bag}', flush=True)
        analysis = analyze_bag(bag, apex_set_point=set_point.xyz)
        return RunResult(name, bag, analysis.t_end, 0.0, analysis)
    overrides = [*seed_overrides(seed), *set_point.law_overrides(), *set_point.drop_overrides(),
                 *extra]
    limit = max_sim if max_sim is not None else 5.0 + 1.5 * strikes

    def attempt() -> RunResult:
        with GraphRun(name, overrides, out_dir, respawn_on_drop=not stop_on_drop) as run:
            run.until(lambda: run.probe.strikes >= strikes
                      or (stop_on_drop and run.probe.drops > 0),
                      max_sim=limit, max_wall=max_wall)
            return run.finish(set_point)

    return run_retrying(attempt)


#: a stalled run (a DDS match that never came) is started again this often in all
START_ATTEMPTS = 3


def run_retrying(attempt: Callable[[], RunResult]) -> RunResult:
    """``attempt()``, started again (START_ATTEMPTS in all) while the graph stalls at its start."""
    for k in range(1, START_ATTEMPTS + 1):
        try:
            return attempt()
        except RunStalled as exc:
            if k == START_ATTEMPTS:
                raise
            print(f'{exc}; starting the run again ({k + 1}/{START_ATTEMPTS})', flush=True)
    raise AssertionError('not reached')


# -- formatting -----------------------------------------------------------------------------
def _cm(value: float | None) -> str:
    return '   -  ' if value is None else f'{value * 100:6.2f}'


def _stats_line(result: RunResult, set_point: SetPoint, skip: int = SKIP_IMPACTS) -> str:
    ball = result.ball
    stats = apex_stats(ball.apexes if ball else [], set_point.xyz, skip=skip)
    mean = '   -  ' if stats.height_mean is None else f'{stats.height_mean:6.3f}'
    return (f'{set_point.label():>26} | {ball.strikes if ball else 0:4d} | '
            f'{count_drops(ball.impacts) if ball else 0:3d} | {stats.flights:4d} | {mean} | '
            f'{_cm(stats.height_rms_error)} | {_cm(stats.horizontal_rms_error)}')


STATS_HEADER = (f'{"set point (x, y) m, h above plane":>26} | hits | drp | used | mean z | '
                f'z RMS cm | xy RMS cm')


# -- experiment 1: juggle -------------------------------------------------------------------
def exp_juggle(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(args.seed)
    x, y = random_annulus_point(rng)
    sp = SetPoint(x, y, args.apex_height)
    print(f'juggle: drop at rest from the apex set point ({x:+.3f}, {y:+.3f}, {sp.z:.3f}) m '
          f'(uniform over the annulus r = {ANNULUS[0]}..{ANNULUS[1]} m, seed {args.seed}); '
          f'first flight vertical; a dropped ball is dropped again; until {args.impacts} '
          f'paddle impacts')
    max_wall = args.max_wall * 60 if args.max_wall else None
    result = juggle_run('juggle', sp, args.out, args.seed, args.impacts, stop_on_drop=False,
                        max_sim=5.0 + 2.0 * args.impacts, max_wall=max_wall)
    ball = result.ball
    stats = apex_stats(ball.apexes, sp.xyz, skip=SKIP_IMPACTS)
    print(f'\njuggle results ({result.bag}):')
    print(f'  paddle impacts {ball.strikes} (asked {args.impacts}), drops '
          f'{count_drops(ball.impacts)}, longest run without a drop {ball.longest_run}')
    print(f'  apex after the first {SKIP_IMPACTS} impacts ({stats.flights} flights): height '
          f'mean {stats.height_mean:.4f} m (set point {sp.z:.3f}), RMS error '
          f'{_cm(stats.height_rms_error).strip()} cm; horizontal RMS error '
          f'{_cm(stats.horizontal_rms_error).strip()} cm')
    print(f'  took {result.sim_time:.1f} s sim, {result.wall_time / 60:.1f} min wall '
          f'(real-time factor {result.sim_time / result.wall_time:.2f}; '
          f'{ball.strikes / result.wall_time * 60:.1f} impacts per wall minute)')
    from juggler_bringup.bag_plots import apex_trace_plot
    path = apex_trace_plot({'juggle': struck_apexes(ball.apexes)}, sp.xyz,
                           args.out / 'juggle_apexes.png',
                           title=f'{ball.strikes} paddle impacts, set point {sp.label()} m')
    print(f'wrote {path}')
    return 0


# -- experiment 2: set points ---------------------------------------------------------------
SETPOINT_TABLE = [
    SetPoint(0.00, 0.45, 0.07 + 0.30), SetPoint(0.00, 0.45, 0.07 + 0.80),
    SetPoint(0.30, 0.32, 0.07 + 0.45), SetPoint(-0.38, 0.12, 0.07 + 0.60),
    SetPoint(0.20, -0.45, 0.07 + 0.70), SetPoint(-0.25, -0.30, 0.07 + 0.40),
]


def exp_setpoints(args: argparse.Namespace) -> int:
    table = SETPOINT_TABLE[:args.count]
    results: dict[str, tuple[tuple[float, float, float], list[Apex]]] = {}
    lines = []
    for k, sp in enumerate(table):
        result = juggle_run(f'setpoint_{k}', sp, args.out, args.seed, args.impacts,
                            reuse=args.reuse)
        lines.append(_stats_line(result, sp))
        results[sp.label()] = (sp.xyz, struck_apexes(result.ball.apexes) if result.ball else [])
        print(STATS_HEADER + '\n' + lines[-1], flush=True)
    print(f'\nset points, {args.impacts} impacts each, errors after the first {SKIP_IMPACTS}:')
    print(STATS_HEADER)
    print('\n'.join(lines))
    from juggler_bringup.bag_plots import setpoint_runs_plot
    print(f'wrote {setpoint_runs_plot(results, SKIP_IMPACTS, args.out / "setpoints.png")}')
    return setpoint_change(args)


def set_point_parameters(sp: SetPoint) -> dict[str, object]:
    return {'apex_height': sp.z, 'apex_position': [sp.x, sp.y]}


def setpoint_change(args: argparse.Namespace) -> int:
    """Juggle at the default set point, change it at ``--change-at`` s sim, watch it converge."""
    old = DEFAULT_SET_POINT
    new = SetPoint(old.x + 0.05, old.y, 0.75)
    overrides = [*seed_overrides(args.seed), *old.law_overrides(), *old.drop_overrides()]
    with GraphRun('setpoint_change', overrides, args.out) as run:
        run.until(lambda: run.monitor.node.sim_time >= args.change_at or run.probe.drops > 0)
        answer = run.probe.set_parameters(set_point_parameters(new))
        t_change = run.monitor.node.sim_time
        print(f'[setpoint_change] at sim {t_change:.2f} s: {old.label()} -> {new.label()}: '
              f'{answer}', flush=True)
        strikes0 = run.probe.strikes
        run.until(lambda: run.probe.strikes >= strikes0 + args.after or run.probe.drops > 0,
                  max_sim=t_change + 2.0 * args.after)
        result = run.finish(new)
    ball = result.ball
    after = flights_after(ball.apexes, ball.impacts, t_change)
    height, horizontal = apex_errors(after, new.xyz)
    tol_z, tol_xy = 0.02, 0.02
    k_z, k_xy = settling_index(height, tol_z), settling_index(horizontal, tol_xy)
    print(f'\nset-point change at {t_change:.2f} s: apex ({old.x:+.2f}, {old.y:+.2f}, '
          f'{old.z:.2f}) -> ({new.x:+.2f}, {new.y:+.2f}, {new.z:.2f}) m; {len(after)} flights '
          f'after it, drops {count_drops(ball.impacts)}')
    print('  flight  height error cm  horizontal error cm')
    for k, (dz, dxy) in enumerate(zip(height, horizontal)):
        print(f'  {k + 1:6d}  {dz * 100:15.2f}  {dxy * 100:19.2f}')
    print(f'  height within {tol_z * 100:.0f} cm from flight {_ordinal(k_z)}, horizontal within '
          f'{tol_xy * 100:.0f} cm from flight {_ordinal(k_xy)} after the change')
    tail = apex_stats(after, new.xyz, skip=max(len(after) - SKIP_IMPACTS, 0))
    print(f'  last {tail.flights} flights: height RMS error {_cm(tail.height_rms_error).strip()} '
          f'cm, horizontal RMS error {_cm(tail.horizontal_rms_error).strip()} cm')
    from juggler_bringup.bag_plots import setpoint_change_plot
    print(f'wrote {setpoint_change_plot(struck_apexes(ball.apexes), t_change, old.xyz, new.xyz, args.out / "setpoint_change.png")}')
    return 0


def _ordinal(index: int | None) -> str:
    return 'never (not settled)' if index is None else str(index + 1)


# -- experiment 3: kicks --------------------------------------------------------------------
def exp_kicks(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(args.seed)
    sp = DEFAULT_SET_POINT
    overrides = [*seed_overrides(args.seed), *sp.law_overrides(), *sp.drop_overrides()]
    angles = rng.uniform(-math.pi, math.pi, args.trials)
    with GraphRun('kicks', overrides, args.out, respawn_on_drop=True) as run:
        next_at = SKIP_IMPACTS
        for trial, angle in enumerate(angles):
            run.until(lambda: run.probe.strikes >= next_at)
            dv = (args.speed * math.cos(angle), args.speed * math.sin(angle), 0.0)
            run.probe.arm_kick(dv)
            run.until(lambda: not run.probe.kick_pending)
            strikes = run.probe.strikes
            print(f'[kicks] trial {trial + 1}: kick ({dv[0]:+.3f}, {dv[1]:+.3f}) m/s at sim '
                  f'{run.probe.kick_times[-1]:.3f} s, after strike {strikes}', flush=True)
            next_at = strikes + args.spacing
        run.until(lambda: run.probe.strikes >= next_at + 1, max_sim=run.monitor.node.sim_time
                  + 2.0 * args.spacing)
        result = run.finish(sp)
    ball = result.ball
    outcomes = [kick_outcome(ball.impacts, ball.apexes, t, sp.xyz, window=args.window,
                             tolerance=args.tolerance) for t in result.probe_kicks]
    print(f'\nkicks: {args.speed} m/s horizontal, random direction (seed {args.seed}), while '
          f'rising; recovered = no drop within {args.window} impacts and the last flight of '
          f'them within {args.tolerance * 100:.0f} cm of the set point horizontally')
    print('  trial  t kick s  peak xy err cm  final xy err cm  flights to <tol  drop  recovered')
    for k, o in enumerate(outcomes):
        print(f'  {k + 1:5d}  {o.t_kick:8.2f}  {_cm(o.peak_horizontal_error):>14}  '
              f'{_cm(o.final_horizontal_error):>15}  '
              f'{"-" if o.flights_to_recover is None else o.flights_to_recover + 1:>15}  '
              f'{"yes" if o.dropped else "no":>4}  '
              f'{"yes" if o.recovered else ("INCOMPLETE" if not o.complete else "no"):>9}')
    print(f'  recovered {sum(o.recovered for o in outcomes)}/{len(outcomes)}')
    from juggler_bringup.bag_plots import apex_trace_plot
    path = apex_trace_plot({'kicked run': struck_apexes(ball.apexes)}, sp.xyz,
                           args.out / 'kicks.png', kicks=result.probe_kicks,
                           horizontal_tolerance=args.tolerance,
                           title=f'{args.speed} m/s horizontal kicks while rising')
    print(f'wrote {path}')
    return 0


# -- experiment 4: bifurcation --------------------------------------------------------------
def ideal_sweep(values: Sequence[float], set_point: SetPoint, record: int) -> list[np.ndarray]:
    """The ideal-paddle core's apex heights (the closed loop (11) with perfect tracking)."""
    from juggler_control.ideal_paddle_sim import apex_height_sweep
    from juggler_control.mirror_law import MirrorLaw
    law = MirrorLaw(apex_height=set_point.z, apex_position=(set_point.x, set_point.y))
    return apex_height_sweep(law, 'kappa1', np.asarray(values, float), transient=200,
                             record=record)


def exp_bifurcation(args: argparse.Namespace) -> int:
    sp = DEFAULT_SET_POINT
    values = list(args.values)
    measured: dict[float, list[float]] = {}
    maps: dict[float, list[tuple[float, float]]] = {}
    for value in values:
        result = juggle_run(f'kappa1_{value:.3f}', sp, args.out, args.seed, args.impacts,
                            extra=[f'mirror_law.kappa1={value}'], reuse=args.reuse)
        apexes = struck_apexes(result.ball.apexes) if result.ball else []
        measured[value] = [a.position[2] for a in apexes[-args.last:]]
        maps[value] = result.ball.return_map if result.ball else []
        print(f'[bifurcation] kappa1 {value:.3f}: {len(apexes)} flights, last: '
              + ', '.join(f'{h:.3f}' for h in measured[value]), flush=True)
    print('\nideal-paddle core (ideal_paddle_sim.apex_height_sweep) ...', flush=True)
    ideal_at = ideal_sweep(values, sp, args.last)
    fine = np.linspace(min(values), max(values), 29)
    ideal_fine = ideal_sweep(fine, sp, 16)
    print(f'\nbifurcation over kappa1 (apex set point {sp.z} m): last {args.last} flights of '
          f'{args.impacts} impacts; levels = clusters split at gaps > {args.level_gap * 100:.1f} '
          f'cm (aperiodic) or the phase means of a period-p orbit; period = smallest p with RMS(apex k+p - apex k) <= {args.period_tol * 100:.0f} cm')
    print('  kappa1  flights  period  lag-1/lag-2 RMS cm  levels  apex levels m (graph)'
          '        ideal core: period, levels m')
    for value, ideal in zip(values, ideal_at):
        h = np.asarray(measured[value])
        period, levels = apex_levels(h, args.period_tol, args.level_gap)
        lags = [float(np.sqrt(np.mean((h[p:] - h[:-p]) ** 2))) if h.size > p else math.nan
                for p in (1, 2)]
        core_period, core = apex_levels(ideal, 1e-3, 2e-3)
        core_text = (f'{_period_text(core_period)}, '
                     + ', '.join(f'{c:.3f}' for c in core[:4]) + (' ...' if len(core) > 4 else '')
                     if len(ideal) else 'ball lost')
        print(f'  {value:6.3f}  {h.size:7d}  {_period_text(period):>6}  '
              f'{lags[0] * 100:8.2f} / {lags[1] * 100:5.2f}  {len(levels):6d}  '
              f'{", ".join(f"{x:.3f}" for x in levels[:4]) + (" ..." if len(levels) > 4 else ""):<27}'
              f'  {core_text}')
    from juggler_bringup.bag_plots import bifurcation_plot, return_maps_plot
    print(f'wrote {bifurcation_plot(measured, dict(zip(fine, ideal_fine)), sp.z, args.out / "bifurcation.png")}')
    chosen = _return_map_values(values, measured, args.period_tol)
    if chosen:
        path = return_maps_plot({f'kappa1 = {v:.3f}': maps[v] for v in chosen}, sp.z,
                                args.out / 'return_maps.png')
        print(f'wrote {path}')
    return 0


def _period_text(period: int | None) -> str:
    return 'none' if period is None else str(period)


def _return_map_values(values: Sequence[float], measured: dict[float, list[float]],
                       tolerance: float) -> list[float]:
    """The largest period-one value and the first period-two value (those that exist)."""
    periods = {v: orbit_period(measured[v], tolerance) for v in values if measured[v]}
    one = [v for v, p in periods.items() if p == 1]
    two = [v for v, p in periods.items() if p == 2]
    return ([max(one)] if one else []) + ([min(two)] if two else [])


# -- experiment 5: observer -----------------------------------------------------------------
def exp_observer(args: argparse.Namespace) -> int:
    sp = DEFAULT_SET_POINT
    clean = juggle_run('observer', sp, args.out, args.seed, 10 ** 6, max_sim=args.duration,
                       extra=args.param)
    _print_observer('observer, no dropped frames', clean)
    lossy = juggle_run('observer_drops', sp, args.out, args.seed, 10 ** 6, max_sim=args.duration,
                       extra=[*args.param, f'stereo_camera.drop_probability={args.drop_probability}'])
    _print_observer(f'observer, drop_probability {args.drop_probability}', lossy)
    from juggler_bringup.bag_plots import write_plots
    for name, result in (('observer', clean), ('observer_drops', lossy)):
        for path in write_plots(result.analysis, args.out / name):
            print(f'wrote {path}')
    return 0


def _print_observer(title: str, result: RunResult) -> None:
    run = result.analysis
    ball = result.ball
    print(f'\n{title} ({result.sim_time:.1f} s sim, {ball.strikes if ball else 0} impacts, '
          f'{count_drops(ball.impacts) if ball else 0} drops):')
    for o in run.observer:
        t = run.series.get(f'observer_error/{o.track_id}', (np.zeros(1),))[0]
        print(f'  track {o.track_id} (ball {o.truth_id}): {o.samples} states, covering '
              f'{t[0]:.2f}..{t[-1]:.2f} s of {run.t_start:.2f}..{run.t_end:.2f} s')
        print(f'    all states: position RMS {o.position_rms * 1000:.2f} mm, velocity RMS '
              f'{o.velocity_rms * 100:.2f} cm/s, position max {o.position_max * 1000:.1f} mm')
        if o.in_flight_position_rms is not None:
            print(f'    in flight: position RMS {o.in_flight_position_rms * 1000:.2f} mm, '
                  f'velocity RMS {o.in_flight_velocity_rms * 100:.2f} cm/s '
                  f'({o.in_flight_samples} states)')
        if o.post_impact_velocity_rms:
            print(f'    after {o.impacts_evaluated} impacts, velocity error with 1..'
                  f'{len(o.post_impact_velocity_rms)} post-impact frames: RMS '
                  + ', '.join(f'{v * 100:.1f}' for v in o.post_impact_velocity_rms)
                  + ' cm/s; max ' + ', '.join(f'{v * 100:.1f}' for v in o.post_impact_velocity_max)
                  + ' cm/s')
    tracks = len(run.observer)
    print(f'  tracks: {tracks} ({"no track lost: one track covered the run" if tracks == 1 else "the track was lost and re-acquired" if tracks > 1 else "no track"})')


# -- experiment 6: wall juggling ------------------------------------------------------------
#: racket hits before the first wall hit (the paddle phase until the apex exceeds 0.75 m)
WALL_PADDLE_HITS = 2
#: sim seconds per wall flight (x_bd = 0.65, apex 0.80 m) and before the first wall hit
WALL_FLIGHT_S, WALL_START_S = 0.62, 2.0


def exp_wall(args: argparse.Namespace) -> int:
    """The ``wall`` scenario (six processes, rendered 120 Hz cameras with 0.5 px noise) until
    ``--hits`` wall hits after the paddle phase, or a drop; scored from the bag's ground truth."""
    sc = scenarios.load('wall')
    height = float(sc.parameter('wall_law', 'apex_height', 0.8))
    target = (float(sc.parameter('wall_law', 'x_bd', 0.65)),
              float(sc.parameter('wall_law', 'y_bd', -0.25)))
    print(f'wall: the wall scenario in lockstep until {args.hits} wall hits (or a drop); target '
          f'(x_bd, y_bd) = ({target[0]:.2f}, {target[1]:.2f}) m, apex set point {height:.2f} m, '
          f'seed {args.seed}')
    racket_hits = args.hits + WALL_PADDLE_HITS + 1
    max_wall = args.max_wall * 60 if args.max_wall else None

    def attempt() -> RunResult:
        with GraphRun('wall', seed_overrides(args.seed), args.out, scenario='wall',
                      record_topics=WALL_RECORD_TOPICS) as run:
            run.until(lambda: run.probe.strikes >= racket_hits or run.probe.drops > 0,
                      max_sim=WALL_START_S + WALL_FLIGHT_S * racket_hits + 5.0,
                      max_wall=max_wall)
            return run.finish(None)

    result = run_retrying(attempt)
    ball = result.ball
    wall = ball.wall if ball else None
    if wall is None:
        print(f'wall: no wall impact in {result.bag}')
        return 1
    from juggler_bringup.bag_analysis import format_wall
    print(f'\nwall results ({result.bag}):')
    for line in format_wall(wall):
        print(line)
    print(f'  took {result.sim_time:.1f} s sim, {result.wall_time / 60:.1f} min wall '
          f'(real-time factor {result.sim_time / result.wall_time:.2f})')
    from juggler_bringup.bag_plots import write_plots
    for path in write_plots(result.analysis, args.out / 'plots'):
        print(f'wrote {path}')
    met = wall.consecutive_wall_hits >= args.hits
    print(f'  {wall.consecutive_wall_hits} consecutive wall hits '
          f'{">=" if met else "<"} {args.hits} asked')
    return 0 if met else 1


# -- command line ---------------------------------------------------------------------------
QUICK = {
    'juggle': {'impacts': 60},
    'setpoints': {'impacts': 18, 'count': 3, 'after': 12, 'change_at': 8.0},
    'kicks': {'trials': 4},
    'bifurcation': {'values': [0.04, 0.09, 0.12, 0.14], 'impacts': 24, 'last': 10},
    'observer': {'duration': 10.0},
    'wall': {'hits': 20},
    'realtime': {'duration': 30.0},
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='juggler experiment', description=__doc__,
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
    return parser


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f'signal {signum}')


def main(argv: list[str] | None = None) -> int:
    signal.signal(signal.SIGTERM, _interrupt)   # kill PID stops the graph like Ctrl-C
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.quick:
        for key, value in QUICK[args.experiment].items():
            setattr(args, key, value)
    args.out = (args.out or Path('runs/experiments') / args.experiment).resolve()
    args.out.mkdir(parents=True, exist_ok=True)
    wall0 = time.monotonic()
    try:
        code = args.handler(args)
    except (ExperimentError, scenarios.ScenarioError) as exc:
        print(f'juggler experiment {args.experiment}: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    print(f'{args.experiment}: {(time.monotonic() - wall0) / 60:.1f} min wall; plots and bags '
          f'in {args.out}')
    return code


if __name__ == '__main__':
    sys.exit(main())
