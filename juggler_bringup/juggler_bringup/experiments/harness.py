"""One run of the graph: the scenario's processes, the recorder and the probe, then the bag.

Every run is a scenario's processes (launcher.GraphProcesses) in their own ROS domain, plus the
recorder on the non-image topics and this process's probe node. The numbers come from the bag
(bag_analysis).
"""

from __future__ import annotations

import math
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

from juggler_bringup import launcher
from juggler_bringup import scenario as scenarios
from juggler_bringup.bag_analysis import RunAnalysis, analyze_bag
from juggler_sim.ball_kick import Kick, kick_schedule_values

from .probe import ExperimentError, ProbeThread, RunStalled
from .set_point import SCENARIO, SetPoint

#: what the bags keep: everything the analysis reads, no images
RECORD_TOPICS = ('/sim/ball_truth', '/sim/impacts', '/ball/states', '/ball/measurements')
#: the wall experiment's bags add the arm (the Fig. 8 racket trace) and the law's reference
WALL_RECORD_TOPICS = (*RECORD_TOPICS, '/joint_states', '/joint_reference')


#: Fast DDS ports of domain d: 7400 + 250 d + 0..249. Domains 215..232 lie above Linux's
#: ephemeral ports (32768..60999) and above the 1..100 that ``isolated_ros_env`` and the tests
#: pick by pid or at random, so runs here never meet theirs.
EXPERIMENT_DOMAINS = range(215, 233)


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
    kicked_balls: list[int] = field(default_factory=list)

    @property
    def ball(self):
        return self.analysis.balls.get(0)


class GraphRun:
    """One scenario graph + recorder + probe; a context manager that always stops them.

    ``until(done)`` blocks (printing progress) until ``done(probe)`` or a time limit.
    ``kicks``: the simulator's kick schedule (``juggler_sim.kick_schedule``), which the probe
    follows on the impacts to record when each landed.
    """

    def __init__(self, name: str, overrides: Sequence[str], out_dir: Path,
                 respawn_on_drop: bool = False, scenario: str = SCENARIO,
                 record_topics: Sequence[str] = RECORD_TOPICS,
                 kicks: Sequence[Kick] = ()) -> None:
        self.name = name
        self.kicks = list(kicks)
        if self.kicks:     # floats throughout: a ROS double array cannot mix in integers
            values = ', '.join(repr(v) for v in kick_schedule_values(self.kicks))
            overrides = [*overrides, f'juggler_sim.kick_schedule=[{values}]']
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
        self.monitor = ProbeThread(respawn_on_drop=self.respawn_on_drop, kicks=self.kicks)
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
                f'drops {p.drops}' + (f' (respawned {p.respawns})' if p.respawns else ''))

    def until(self, done: Callable[[], bool], max_sim: float | None = None,
              max_wall: float | None = None, period_s: float = 15.0) -> bool:
        """Run until ``done()``; False if a time limit came first. A dead node raises."""
        deadline = time.monotonic() + max_wall if max_wall else math.inf
        limited = {'hit': False}
        last = {'sim': -1.0, 'wall': time.monotonic()}

        def finished() -> bool:
            if done():
                return True
            if self.probe.ended:     # whatever ``done`` waits for cannot come any more
                print(f'[{self.name}] ball lost ({self.probe.drops} drops, {self.probe.lost} '
                      f'without a floor bounce, {self.probe.respawns} respawns): run ended',
                      flush=True)
                limited['hit'] = True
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
        kicks, kicked = list(self.probe.kick_times), list(self.probe.kicked_balls)
        print(self.progress(), flush=True)
        self.__exit__()
        _ensure_closed(self.bag)
        analysis = analyze_bag(self.bag, apex_set_point=set_point.xyz if set_point else None)
        return RunResult(self.name, self.bag, sim_time, wall, analysis, kicks, kicked)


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
