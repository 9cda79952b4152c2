"""``juggler experiment faults``: link cuts, packet loss and node kills in real time, timed.

Each trial is one ``juggler run one_ball --realtime`` (a subprocess; over three hosts for the
link faults). The faults are made while it juggles, at its sim time (its progress lines):

- ``cut``: the control host's link down for each of ``--cuts`` seconds (link_fault), the balls
  dropped again (``sim/reset_balls``) ``RESET_AFTER_S`` after the link is back;
- ``loss``: ``--loss`` % of the control host's packets dropped each way for ``LOSS_S``;
- ``kill``: ``kill -9`` of each of ``--kill`` (a node name) at ``FAULT_AT_S``, with ``--respawn``
  (the balls dropped again once it is back) or without (``juggler run`` must exit non-zero,
  naming it).

What is timed comes from the driver's side: the simulator's stops (juggler_sim.command_watchdog,
its log: zero torque this long after it took the last command; the command's age at that tick;
when a fresh command resumed), the arm at rest (``/joint_states`` velocities), the next paddle
strike (``/sim/impacts``), all against the wall-clock instants of the faults (real-time stamps are
wall clock). The machine's load average is printed beside every trial: real-time figures depend
on it and are reported (docs/results.md), never asserted in a test.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from juggler_bringup import link_fault
from juggler_bringup.launcher import isolated_ros_env, started_processes
from juggler_bringup.netns_hosts import NetnsHosts

THREE_HOSTS = (
    "juggler_sim,stereo_camera;stereo_processor,ball_observer;mirror_law,torque_controller"
)
CONTROL_HOST = 2
#: sim seconds of juggling before the first fault, and between faults
FAULT_AT_S = 6.0
FAULT_SPACING_S = 8.0
#: wall seconds after a link is back (or a node is back) before the balls are dropped again
RESET_AFTER_S = 0.5
LOSS_S = 8.0
#: sim seconds of the lockstep run under packet loss
LOCKSTEP_S = 4.0
#: sim seconds the cut trial runs on after its last fault
SETTLE_S = 6.0
#: the arm counts as at rest once every joint is slower than this for ``REST_FOR_S``
REST_SPEED = 0.05
REST_FOR_S = 0.2
RECORDED = ['/sim/impacts', '/diagnostics', '/joint_states']

_STOP = re.compile(r'zero torque from t = ([\d.]+) s: ([\d.]+) ms after taking the last command, '
                   r'which was ([\d.]+) ms old')
_RESUME = re.compile(r'resumed at t = ([\d.]+) s: zero torque for ([\d.]+) s')
_T0 = re.compile(r'tick 0 at ([\d.]+) s \(wall clock\)')


@dataclass
class SimStop:
    at: float               # wall clock of the first zero-torque tick
    since_taken_ms: float
    command_age_ms: float
    resumed: float | None = None   # wall clock of the first fresh command again


def sim_stops(log: Path) -> list[SimStop]:
    """The simulator's stops from its log, in wall-clock instants."""
    t0, stops = 0.0, []
    for line in log.read_text(errors='replace').splitlines():
        if m := _T0.search(line):
            t0 = float(m.group(1))
        elif m := _STOP.search(line):
            stops.append(SimStop(t0 + float(m.group(1)), float(m.group(2)), float(m.group(3))))
        elif (m := _RESUME.search(line)) and stops:
            stops[-1].resumed = t0 + float(m.group(1))
    return stops


class JugglerRun:
    """``juggler run`` as a subprocess; its output read on a thread (sim time, respawns)."""

    def __init__(self, argv: list[str], log_dir: Path) -> None:
        self.log_dir = log_dir
        self.lines: list[str] = []
        self.sim_time = 0.0
        self.proc = subprocess.Popen([sys.executable, '-m', 'juggler_bringup.cli', 'run', *argv,
                                      '--log-dir', str(log_dir)],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)
            if m := re.search(r'sim time\s+([\d.]+) s', line):
                self.sim_time = float(m.group(1))

    def wait_sim(self, seconds: float, timeout: float = 300.0) -> None:
        deadline = time.monotonic() + timeout
        while self.sim_time < seconds:
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f'the run ended or hung before sim time {seconds}: '
                                   + ''.join(self.lines[-20:]))
            time.sleep(0.05)

    def pid_of(self, node: str) -> int:
        return started_processes(self.log_dir)[node]

    def stop(self, timeout: float = 120.0) -> int:
        """Ctrl-C: the run stops the recorder (closing the bag), then the graph."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        return self.finish(timeout)

    def finish(self, timeout: float = 300.0) -> int:
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.send_signal(signal.SIGINT)
            rc = self.proc.wait(timeout=60)
        self._reader.join(timeout=5)
        return rc

    def text(self) -> str:
        return ''.join(self.lines)


class BallResetter:
    """A helper process in the run's domain that drops the scenario's balls again on request
    (``sim/reset_balls``), started once and discovered before the faults."""

    def __init__(self, env: dict[str, str]) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'juggler_bringup.fault_experiment', 'reset-balls'], env=env,
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def reset(self) -> float | None:
        """Reset now; the wall instant the simulator answered (None: it did not)."""
        self.proc.stdin.write('reset\n')
        self.proc.stdin.flush()
        answer = self.proc.stdout.readline().split()
        return float(answer[1]) if answer[:1] == ['ok'] else None

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)


def _reset_balls_main() -> int:
    import rclpy

    from juggler_interfaces import topics
    from juggler_msgs.srv import ResetBalls
    rclpy.init()
    node = rclpy.create_node('fault_experiment_reset')
    client = node.create_client(ResetBalls, topics.SIM_RESET_BALLS)
    client.wait_for_service(timeout_sec=60.0)
    for _ in sys.stdin:
        future = client.call_async(ResetBalls.Request(respawn=True))
        rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
        ok = future.result() is not None and future.result().success
        print(f'ok {time.time():.3f}' if ok else 'failed', flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


def wait_commanded(log: Path, fresh_for: float = 0.3, timeout: float = 60.0) -> bool:
    """Wait until the simulator applies fresh commands and has for ``fresh_for`` s (its log:
    the newest stop resumed that long ago); False if not within ``timeout``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        stops = sim_stops(log) if log.is_file() else []
        if stops and stops[-1].resumed is not None and \
                time.time() - stops[-1].resumed >= fresh_for:
            return True
        time.sleep(0.05)
    return False


@dataclass
class BagTimes:
    strikes: list[float] = field(default_factory=list)   # wall instants of paddle impacts
    drops: list[float] = field(default_factory=list)
    #: (wall instant, largest joint speed) of every joint state
    speeds: list[tuple[float, float]] = field(default_factory=list)


def bag_times(bag: Path) -> BagTimes:
    from rosbags.highlevel import AnyReader

    from juggler_bringup.bag_analysis.reading import stamp_seconds
    from juggler_bringup.scoring import is_drop, is_strike
    out, previous = BagTimes(), {}
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic in ('/sim/impacts', '/joint_states')]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            t = stamp_seconds(msg.header)
            if conn.topic == '/joint_states':
                out.speeds.append((t, max(abs(float(v)) for v in msg.velocity)))
                continue
            body = str(msg.body)
            if is_strike(body):
                out.strikes.append(t)
            if is_drop(previous.get(msg.ball_id), body):
                out.drops.append(t)
            previous[msg.ball_id] = body
    out.strikes.sort()
    out.speeds.sort()
    return out


def at_rest_after(speeds: list[tuple[float, float]], t: float) -> float | None:
    """First instant after ``t`` from which every joint state for ``REST_FOR_S`` is at rest."""
    since = None
    for ts, speed in speeds:
        if ts < t:
            continue
        if speed >= REST_SPEED:
            since = None
        elif since is None:
            since = ts
        elif ts - since >= REST_FOR_S:
            return since
    return None


def _first_after(times: list[float], t: float) -> float | None:
    return next((x for x in times if x > t), None)


def _ms(x: float | None) -> str:
    return '-' if x is None else f'{x * 1e3:.0f} ms'


def _load() -> str:
    return f'load average {os.getloadavg()[0]:.1f} (1 min), {os.cpu_count()} CPUs'


def _stop_lines(stops: list[SimStop], start: float, end: float) -> tuple[SimStop | None, str]:
    """The simulator's stop in progress at ``start`` or the first begun in [start, end]."""
    going = next((s for s in stops if s.at < start and (s.resumed is None or s.resumed > start)),
                 None)
    if going is not None:
        return None, (f'the arm was already at zero torque (late commands) since '
                      f'{(start - going.at) * 1e3:.0f} ms before')
    stop = next((s for s in stops if start <= s.at <= end), None)
    if stop is None:
        return None, 'no zero-torque stop in the window'
    return stop, (f'zero torque {stop.since_taken_ms:.1f} ms after the simulator took the last '
                  f'command (command {stop.command_age_ms:.1f} ms old at that tick)')


def trial_cuts(args: argparse.Namespace) -> int:
    recovery = os.environ.get('JUGGLER_DDS_RECOVERY', 'fast')
    name = f'cuts-{recovery}'
    bag, logs = args.out / name, args.out / f'{name}_logs'
    duration = 600.0   # stopped after the last fault (a fault's own length varies with load)
    print(f'== {name}: cuts {args.cuts} s of host {CONTROL_HOST} (control), DDS recovery '
          f'{recovery}; {_load()}', flush=True)
    run = JugglerRun(['one_ball', '--realtime', '--hosts', args.hosts, '--duration',
                      str(duration), '--seed', str(args.seed), '--record', str(bag),
                      '--record-topics', *RECORDED], logs)
    faults: list[tuple[str, float, float, float | None]] = []   # kind, start, end, reset
    at = FAULT_AT_S
    resetter = None
    try:
        resetter = BallResetter(NetnsHosts(len(args.hosts.split(';')), run.proc.pid).env(
            isolated_ros_env(_domain_of(run))))
        for seconds in args.cuts:
            run.wait_sim(at)
            # cut while the arm is commanded: a stop already going on (a loaded machine's
            # late commands) would leave nothing to time
            commanded = wait_commanded(logs / 'juggler_sim.log')
            down, up = link_fault.cut(run.proc.pid, CONTROL_HOST, seconds)   # no start-up lag
            time.sleep(RESET_AFTER_S)
            faults.append((f'cut {seconds:g} s' + ('' if commanded else ' (arm stopped before)'),
                           down, up, resetter.reset()))
            at = run.sim_time + FAULT_SPACING_S
        if args.loss:
            run.wait_sim(at)
            out = _link_fault('loss', str(run.proc.pid), str(CONTROL_HOST), str(args.loss),
                              str(LOSS_S))
            m = re.search(r'from ([\d.]+) to ([\d.]+)', out)
            print(f'  loss: {out.strip()}')
            faults.append((f'{args.loss:g} % loss', float(m.group(1)), float(m.group(2)), None))
        run.wait_sim(run.sim_time + SETTLE_S)
    finally:
        if resetter is not None:
            resetter.close()
        rc = run.stop()
        (args.out / f'{name}.out').write_text(run.text())
    print(f'  juggler run exited {rc}; {_load()}')
    stops, times = sim_stops(logs / 'juggler_sim.log'), bag_times(bag)
    for kind, start, end, reset in faults:
        print(f'  {kind} (link down {end - start:.3f} s):')
        if kind.startswith('cut'):
            stop, text = _stop_lines(stops, start, end)
            print(f'    stop: {text}; the stop began {_ms(stop and stop.at - start)} after the '
                  f'link went down')
            resumed = next((s.resumed for s in stops if s.resumed and s.resumed > end), None)
            print(f'    fresh commands again {_ms(resumed and resumed - end)} after the link was '
                  f'back; next paddle strike {_ms(_strike_after(times, reset, end))} after it '
                  f'(balls dropped again {_ms(reset - end)} after it)')
        else:
            inside = [s for s in stops if start <= s.at <= end]
            strikes = [t for t in times.strikes if start <= t <= end]
            drops = [t for t in times.drops if start <= t <= end]
            before = [t for t in times.strikes if start - (end - start) <= t < start]
            print(f'    {len(inside)} zero-torque stops, {len(strikes)} strikes and {len(drops)} '
                  f'drops in {end - start:.1f} s (strikes in the same time before: '
                  f'{len(before)}); longest stop '
                  f'{_ms(max((s.resumed - s.at for s in inside if s.resumed), default=None))}')
    return 0


def _link_fault(*argv: str) -> str:
    done = subprocess.run([sys.executable, '-m', 'juggler_bringup.link_fault', *argv],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f'link_fault {" ".join(argv)} failed: {done.stderr[-2000:]}')
    return done.stdout


def _strike_after(times: BagTimes, reset: float | None, end: float) -> float | None:
    t = _first_after(times.strikes, reset if reset is not None else end)
    return None if t is None else t - end


def _domain_of(run: JugglerRun) -> int:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if m := re.search(r'ROS_DOMAIN_ID=(\d+)', run.text()):
            return int(m.group(1))
        time.sleep(0.1)
    raise RuntimeError('juggler run printed no ROS_DOMAIN_ID: ' + run.text()[-2000:])


def trial_kill(args: argparse.Namespace, node: str, respawn: bool) -> int:
    name = f'kill-{node}-{"respawn" if respawn else "no-respawn"}'
    bag, logs = args.out / name, args.out / f'{name}_logs'
    duration = 600.0   # stopped once measured (or, without respawn, by the death itself)
    print(f'== {name}: kill -9 {node} at sim {FAULT_AT_S:g} s; {_load()}', flush=True)
    run = JugglerRun(['one_ball', '--realtime', '--duration', str(duration), '--seed',
                      str(args.seed), '--record', str(bag), '--record-topics', *RECORDED,
                      *(['--respawn'] if respawn else [])], logs)
    reset = back = resetter = None
    try:
        resetter = BallResetter(isolated_ros_env(_domain_of(run)))
        run.wait_sim(FAULT_AT_S)
        wait_commanded(logs / 'juggler_sim.log', timeout=5.0)
        pid = run.pid_of(node)
        os.kill(pid, signal.SIGKILL)
        killed = time.time()
        if respawn:
            deadline = time.monotonic() + 60
            while not (m := re.search(rf'node {node} died .* at ([\d.]+) \(wall clock\)',
                                      run.text())) and time.monotonic() < deadline:
                time.sleep(0.05)
            back = float(m.group(1)) if m else None
            time.sleep(2.0)   # the new process starts its node and discovers the graph
            reset = resetter.reset()
            run.wait_sim(run.sim_time + SETTLE_S + 4.0)
    finally:
        if resetter is not None:
            resetter.close()
        rc = run.stop() if respawn else run.finish()
        (args.out / f'{name}.out').write_text(run.text())
    out = run.text()
    named = f'node {node} died (exit code -9)' in out
    print(f'  juggler run exited {rc}; it named the dead node: {named}; {_load()}')
    stops, times = sim_stops(logs / 'juggler_sim.log'), bag_times(bag)
    stop, text = _stop_lines(stops, killed, killed + 5.0)
    print(f'  stop: {text}; began {_ms(stop and stop.at - killed)} after the kill')
    rest = at_rest_after(times.speeds, killed)
    print(f'  arm at rest (every joint < {REST_SPEED} rad/s for {REST_FOR_S} s) '
          f'{_ms(rest and rest - killed)} after the kill')
    if respawn:
        print(f'  started again {_ms(back and back - killed)} after the kill; balls dropped again '
              f'{_ms(reset and reset - killed)} after it; next paddle strike '
              f'{_ms((s := _first_after(times.strikes, reset or killed)) and s - killed)} after '
              f'the kill')
    # with respawn the run is stopped by Ctrl-C (130); without, the death ends it (1)
    return 0 if rc == (130 if respawn else 1) and named else 1


def _truth(bag: Path) -> tuple:
    import numpy as np

    from juggler_bringup.bag_analysis.reading import read_bag
    run = read_bag(bag)
    t, p, v = run.truth[0].arrays()
    return [(i.t, i.body) for i in run.impacts], np.stack([t, *p.T, *v.T])


def _rtf(text: str) -> float:
    return float(re.findall(r'real-time factor\s+([\d.]+)', text)[-1])


def trial_lockstep_loss(args: argparse.Namespace) -> int:
    """Lockstep over three hosts with ``--loss`` % on the control host's link from sim 0.5 s to
    the end, against one host: identical ground truth is the claim; the real-time factors."""
    import numpy as np
    print(f'== lockstep-loss: one_ball {LOCKSTEP_S:g} s seed {args.seed}, one host vs three '
          f'hosts with {args.loss:g} % loss each way on host {CONTROL_HOST}; {_load()}',
          flush=True)
    runs = {}
    for name, extra in (('lockstep-one-host', []), ('lockstep-loss', ['--hosts', args.hosts])):
        bag = args.out / name
        run = JugglerRun(['one_ball', '--duration', str(LOCKSTEP_S), '--seed', str(args.seed),
                          '--record', str(bag), '--record-topics', '/sim/ball_truth',
                          '/sim/impacts', *extra], args.out / f'{name}_logs')
        fault = None
        try:
            if extra:
                run.wait_sim(0.5, timeout=600)
                fault = subprocess.Popen(
                    [sys.executable, '-m', 'juggler_bringup.link_fault', 'loss',
                     str(run.proc.pid), str(CONTROL_HOST), str(args.loss), '3600'],
                    stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            rc = run.finish(timeout=1800)
        finally:
            dropped = ''
            if fault is not None:
                fault.send_signal(signal.SIGINT)   # it deletes the rules (if any are left)
                dropped = fault.communicate(timeout=30)[0].strip()
            (args.out / f'{name}.out').write_text(run.text())
        runs[name] = (rc, run.text(), _truth(bag) if rc == 0 else None)
        print(f'  {name}: exited {rc}, real-time factor {_rtf(run.text()):.3f}; {_load()}'
              + (f'\n    {dropped}' if dropped else ''))
    (rc_a, _, a), (rc_b, _, b) = runs.values()
    same = a is not None and b is not None and a[0] == b[0] and np.array_equal(a[1], b[1])
    print(f'  ground truth identical: {same}'
          + (f' ({a[1].shape[1]} truth states, {len(a[0])} impacts)' if same else ''))
    return 0 if same else 1


def exp_faults(args: argparse.Namespace) -> int:
    code = 0
    if 'lockstep-loss' in args.trials and args.loss:
        code |= trial_lockstep_loss(args)
    if 'cuts' in args.trials:
        code |= trial_cuts(args)
    if 'kills' in args.trials:
        for node in args.kill:
            code |= trial_kill(args, node, respawn=True)
        code |= trial_kill(args, args.kill[-1], respawn=False)
    return code


def add_parser(add) -> None:
    """Register the experiment with experiments.build_parser's ``add``."""
    p = add('faults', 'real time: link cuts, packet loss, node kills, timed from the driver',
            exp_faults)
    p.add_argument('--trials', nargs='+', choices=['cuts', 'kills', 'lockstep-loss'],
                   default=['cuts', 'kills', 'lockstep-loss'])
    p.add_argument('--hosts', default=THREE_HOSTS, help='the cut trial\'s hosts (three)')
    p.add_argument('--cuts', type=float, nargs='+', default=[0.5, 3.0], help='seconds (0.5 3)')
    p.add_argument('--loss', type=float, default=5.0, help='percent each way, 0: none (5)')
    p.add_argument('--kill', nargs='+', default=['ball_observer', 'mirror_law',
                                                 'torque_controller'])


if __name__ == '__main__':
    if sys.argv[1:] == ['reset-balls']:
        sys.exit(_reset_balls_main())
    print('usage: python -m juggler_bringup.fault_experiment reset-balls (or: juggler '
          'experiment faults)', file=sys.stderr)
    sys.exit(2)
