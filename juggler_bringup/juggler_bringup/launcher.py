"""Start a scenario's node graph as processes, watch it, stop it cleanly.

The thin stand-in for ``ros2 launch`` (not on PyPI): one process per node (or all node classes
in one process with ``composed``), each started through the ament index like ``ros2 run``
with ``--ros-args --params-file``. If any node dies the whole run is stopped and reported, or,
with a restart policy (``respawn``, as ``ros2 launch``'s ``respawn=True``), the node is started
again with the same command, reported, up to ``MAX_RESPAWNS`` times per node;
Ctrl-C stops every process (SIGINT, then SIGTERM, then SIGKILL) so nothing is left behind.
"""

from __future__ import annotations

import ctypes
import os
import random
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from juggler_bringup.executables import executable_path
from juggler_bringup.scenario import NodeSpec, Scenario
from juggler_interfaces.dds_profile import ensure_fastdds_profile

#: Fast DDS's port mapping: a participant of domain d binds UDP ports 7400 + 250 d + offset.
DDS_PORT_BASE, DDS_PORTS_PER_DOMAIN = 7400, 250
#: domains a run picks from (their ports stay below Linux's ephemeral range, 32768 and up)
RUN_DOMAINS = range(1, 101)


def _bound_udp_ports() -> set[int]:
    ports: set[int] = set()
    for table in ('/proc/net/udp', '/proc/net/udp6'):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        ports.update(int(line.split()[1].rsplit(':', 1)[1], 16) for line in lines)
    return ports


def free_domain_id(candidates: range = RUN_DOMAINS) -> int:
    """A domain of ``candidates`` that no DDS participant on this host uses now.

    Two runs in one domain drive each other's clocks and observers (seen: a test's synthetic
    ball states reached a juggling mirror law); a domain counts as used when a UDP port of its
    range is bound.
    """
    used = {(p - DDS_PORT_BASE) // DDS_PORTS_PER_DOMAIN for p in _bound_udp_ports()
            if p >= DDS_PORT_BASE}
    free = [d for d in candidates if d not in used]
    if not free:
        raise RuntimeError(f'every ROS domain of {candidates} is in use on this host')
    return random.Random(os.getpid() ^ time.time_ns()).choice(free)


def isolated_ros_env(domain_id: int | None = None) -> dict[str, str]:
    """Environment for a run that hears no other run: own domain id, localhost discovery.

    Without ``domain_id`` (and no ROS_DOMAIN_ID set by the user) a domain nobody on this host
    uses is picked.
    """
    env = dict(os.environ)
    if domain_id is None:
        domain_id = int(env.get('ROS_DOMAIN_ID', '0')) or free_domain_id()
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    env['PYTHONUNBUFFERED'] = '1'
    ensure_fastdds_profile(env)   # shared-memory segments big enough for stereo images
    return env


#: in a run's log folder: one line per process started, ``name<TAB>pid<TAB>command``
PROCESSES_FILE = 'processes.tsv'


def started_processes(log_dir: Path) -> dict[str, int]:
    """name -> pid of every process a graph started with ``log_dir`` (PROCESSES_FILE)."""
    path = log_dir / PROCESSES_FILE
    if not path.is_file():
        return {}
    rows = (line.split('\t') for line in path.read_text().splitlines() if line)
    return {row[0]: int(row[1]) for row in rows}


@dataclass
class NodeProcess:
    name: str
    command: list[str]
    process: subprocess.Popen
    log_path: Path

    #: how many times this node was started again after it died
    respawns: int = 0

    def tail(self, lines: int = 15) -> str:
        try:
            return ''.join(self.log_path.read_text(errors='replace').splitlines(True)[-lines:])
        except OSError:
            return ''


#: a node that died this many times is not started again (a crash loop ends the run)
MAX_RESPAWNS = 10
#: processes never respawned: a new recorder would start the bag over
NOT_RESPAWNED = ('recorder',)

#: with ``rt_priority`` P, each node runs at P + its stage here: a frame's later stages above
#: its earlier ones, so a frame in flight is finished before the next one is started (under
#: SCHED_FIFO, equal priorities run to completion in turn: the law waited for the camera's next
#: render and the processor's next frame), and the torque loop (the hardware's cycle and its
#: controller, 500 Hz, microseconds of work each) above the whole frame chain. Not named: stage 0.
PIPELINE_STAGES = {
    'stereo_camera': 0, 'drawn_camera': 0,
    'stereo_processor': 1,
    'ball_observer': 2,
    'mirror_law': 3, 'wall_law': 3,
    'sim': 4, 'rigid_body_driver': 4, 'torque_controller': 4, 'ros2_control_bridge': 4,
}
#: with ``rt_priority``, the nice value of the graph's extra processes (the recorder)
EXTRA_NICE = -10
#: with ``rt_priority``, the SCHED_FIFO priority of the launcher itself (the supervisor that
#: notices a dead node and starts it again): above every normal process, below the whole graph.
#: Measured: as a normal process beside a graph under SCHED_FIFO on a loaded machine, it took
#: 2.4-7.3 s to start a killed node again (docs/results.md, issue 14).
SUPERVISOR_RT_PRIORITY = 1


def supervise_at_rt_priority() -> None:
    """Run the calling thread (the launcher's main thread: its watch loop, and the threads it
    starts from now on) under SCHED_FIFO ``SUPERVISOR_RT_PRIORITY``. Its children do not keep
    it: :meth:`GraphProcesses._start` sets each one's policy (``_set_scheduling``)."""
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(SUPERVISOR_RT_PRIORITY))


def _set_scheduling(rt_priority: int) -> None:
    """In a child before exec: SCHED_FIFO at ``rt_priority``, or the normal policy (which a
    child of a launcher under ``supervise_at_rt_priority`` would otherwise inherit)."""
    if rt_priority > 0:   # PermissionError (no CAP_SYS_NICE) fails the start loudly
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))
    elif os.sched_getscheduler(0) != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


@dataclass
class GraphProcesses:
    """The running processes of one graph; a context manager that always stops them."""

    scenario: Scenario
    log_dir: Path
    env: dict[str, str]
    composed: bool = False
    #: > 0: the graph's nodes run under SCHED_FIFO at this priority (as a hardware driver's
    #: control loop does on a real-time kernel); 0: the default scheduler
    rt_priority: int = 0
    processes: list[NodeProcess] = field(default_factory=list)
    #: (node name, command) -> the command that runs it on its host (``netns_hosts``)
    place: Callable[[str, list[str]], list[str]] | None = None

    def __enter__(self) -> 'GraphProcesses':
        self.log_dir.mkdir(parents=True, exist_ok=True)
        (self.log_dir / PROCESSES_FILE).write_text('')
        params = self.scenario.write_params_file(self.log_dir / 'params.yaml')
        if self.composed:
            spec = ','.join(f'{n.package}/{n.executable}/{n.name}' for n in self.scenario.nodes)
            exe = executable_path('juggler_bringup', 'composed')
            self._start('composed', [str(exe), '--nodes', spec, '--params-file', str(params)],
                        self.rt_priority)
        else:
            for node in self.scenario.nodes:
                command = node_command(node, params)
                self._start(node.name, self.place(node.name, command) if self.place else command,
                            self._priority_of(node))
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _priority_of(self, node: NodeSpec) -> int:
        """``rt_priority`` plus the node's stage (``PIPELINE_STAGES``); 0 without it."""
        if self.rt_priority <= 0:
            return 0
        return self.rt_priority + PIPELINE_STAGES.get(node.executable, 0)

    def _start(self, name: str, command: list[str], rt_priority: int = 0, nice: int = 0,
               replaces: NodeProcess | None = None) -> None:
        log_path = self.log_dir / f'{name}.log'
        log = open(log_path, 'ab' if replaces else 'wb')   # a respawn's log goes on the first

        def before_exec() -> None:
            die_with_parent()
            _set_scheduling(rt_priority)
            if nice:
                os.nice(nice)
        # Own session: Ctrl-C in the terminal reaches the launcher only, which then stops the
        # nodes in order instead of all of them racing.
        proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                start_new_session=True, preexec_fn=before_exec)
        log.close()
        started = NodeProcess(name, command, proc, log_path)
        if replaces is None:
            self.processes.append(started)
        else:
            started.respawns = replaces.respawns + 1
            self.processes[self.processes.index(replaces)] = started
        with open(self.log_dir / PROCESSES_FILE, 'a') as table:
            table.write(f'{name}\t{proc.pid}\t{shlex.join(command)}\n')

    def add(self, name: str, command: list[str]) -> None:
        """Start one more process (a recorder, say) that is stopped with the graph.

        Not under ``rt_priority``: the kernel's RT throttling (95 % of each second) bounds what
        all real-time tasks together may use, and a recorder there pushed the graph over it
        (measured: every node frozen 50 ms once a second, docs/results.md). With it, nice
        ``EXTRA_NICE`` instead: a larger fair share (a recorder at nice 0 on the loaded machine
        lost 95 % of the joint states), never above the graph's cycle."""
        self._start(name, command, nice=EXTRA_NICE if self.rt_priority > 0 else 0)

    def dead(self) -> list[NodeProcess]:
        return [p for p in self.processes if p.process.poll() is not None]

    def respawn(self, dead: NodeProcess) -> NodeProcess | None:
        """Start a dead node again with its command, scheduling and log; the new process, or
        None when it may not be (the recorder, or ``MAX_RESPAWNS`` reached)."""
        if dead.name in NOT_RESPAWNED or dead.respawns >= MAX_RESPAWNS:
            return None
        node = next((n for n in self.scenario.nodes if n.name == dead.name), None)
        priority = self.rt_priority if node is None else self._priority_of(node)
        # what the dead node left in its process group (its helpers) goes first
        self.stop(grace_s=1.0, only=(dead.name,))
        self._start(dead.name, dead.command, priority, replaces=dead)
        return next(p for p in self.processes if p.name == dead.name)

    def stop(self, grace_s: float = 5.0, only: tuple[str, ...] = ()) -> None:
        """SIGINT every process group (or those of the processes named ``only``), then
        SIGTERM, then SIGKILL.

        A group is signalled while any process of it lives, even when its node has already
        exited: a node that died leaves its own children (helpers it started) behind in its
        group, and they must not outlive the run.
        """
        groups = [p.process.pid for p in reversed(self.processes)  # each node leads its group
                  if not only or p.name in only]
        for sig, wait in ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            alive = self._alive_groups(groups)
            if not alive:
                return
            for pgid in alive:
                try:
                    os.killpg(pgid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            while time.monotonic() < deadline and self._alive_groups(alive):
                time.sleep(0.05)

    def _alive_groups(self, groups: list[int]) -> list[int]:
        """The process groups of ``groups`` that still have a live (not zombie) process."""
        for p in self.processes:
            p.process.poll()  # reap the nodes that exited, so they stop counting
        live = live_process_groups()
        return [g for g in groups if g in live]


def live_process_groups() -> set[int]:
    """Process group ids of every live process on the host (zombies excluded), from /proc.

    (A zombie is still a member of its group for ``killpg``; the helper of a dead node is
    reaped by init, which in a container may never happen, so zombies must not count.)
    """
    groups: set[int] = set()
    for entry in os.scandir('/proc'):
        if not entry.name.isdigit():
            continue
        try:
            with open(f'/proc/{entry.name}/stat', 'rb') as f:
                stat = f.read()
        except OSError:
            continue
        # pid (comm) state ppid pgrp ...: comm may hold spaces and parentheses
        fields = stat[stat.rfind(b')') + 2:].split()
        if len(fields) > 2 and fields[0] not in (b'Z', b'X'):
            groups.add(int(fields[2]))
    return groups


def die_with_parent() -> None:
    """In the child before exec: get SIGTERM when the launcher dies, even by SIGKILL.

    Nodes run in their own sessions (so Ctrl-C reaches the launcher only); without this a
    killed launcher would leave the whole graph running, still holding its DDS domain.
    """
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


_PR_SET_PDEATHSIG = 1


def node_command(node: NodeSpec, params_file: Path, extra_ros_args: list[str] | None = None
                 ) -> list[str]:
    """The command line ``ros2 run PACKAGE EXECUTABLE --ros-args ...`` would execute."""
    return [str(executable_path(node.package, node.executable)), '--ros-args',
            '-r', f'__node:={node.name}', '--params-file', str(params_file),
            *(extra_ros_args or [])]


def watch(graph: GraphProcesses, done: Callable[[], bool], progress: Callable[[], str] | None,
          period_s: float = 1.0, respawn: bool = False) -> list[NodeProcess]:
    """Block until ``done()`` or a process dies; print ``progress()`` each period.

    With ``respawn`` a dead node is reported on stderr and started again
    (:meth:`GraphProcesses.respawn`); the watch ends only for one that may not be.
    Returns the processes that died and were not started again (empty on a normal end).
    """
    last = 0.0
    while True:
        dead = graph.dead()
        if respawn and dead:
            dead = [p for p in dead if not _respawned(graph, p)]
        if dead or done():
            if progress is not None and sys.stdout.isatty():
                print()
            return dead
        now = time.monotonic()
        if progress is not None and now - last >= period_s:
            line = progress()
            if sys.stdout.isatty():
                print('\r' + line.ljust(100), end='', flush=True)
            else:
                print(line, flush=True)
            last = now
        time.sleep(0.05)


def _respawned(graph: GraphProcesses, dead: NodeProcess) -> bool:
    again = graph.respawn(dead)
    if again is None:
        return False
    print(f'\nnode {dead.name} died (exit code {dead.process.returncode}); started it again '
          f'(respawn {again.respawns} of at most {MAX_RESPAWNS}, pid {again.process.pid}) at '
          f'{time.time():.3f} (wall clock)', file=sys.stderr, flush=True)
    return True


def default_log_dir(scenario: str) -> Path:
    return Path(tempfile.mkdtemp(prefix=f'juggler-{scenario}-'))
