"""``juggler experiment faults``: link cuts, packet loss and node kills in real time, timed.

Each trial is one ``juggler run one_ball --realtime`` (a subprocess, fault_run; over three hosts
for the link faults; ``--rt-priority P`` passed on). The faults come mid-juggle: after sim
``FAULT_AT_S`` and a paddle strike (up to ``JUGGLE_WAIT_S``), with the arm commanded:

- ``cut``: the control host's link down for each of ``--cuts`` seconds (link_fault);
- ``loss``: ``--loss`` % of the control host's packets dropped each way for ``LOSS_S``;
- ``kill``: ``kill -9`` of each of ``--kill`` (a node name), with ``--respawn`` or without
  (``juggler run`` must exit non-zero, naming it).

After a cut or a respawned node the balls are dropped again (``RESET_AFTER_S`` after the link
or ``2 s`` after the node is back) and, should the law miss the new ball, a new one is spawned
after each drop (at most ``RESPAWNS``): the trial measures when the graph juggles again, the
next paddle strike, and counts the strikes and drops of the ``JUGGLE_FOR_S`` after it. The
strikes, drops and new balls are the fault monitor's (fault_monitor: a helper in the run's
domain, under SCHED_FIFO beside a real-time graph, which also logs every node's /diagnostics to
``LOG_DIR/diagnostics.jsonl``).

What is timed comes from the driver's side: the simulator's stops (driver_stops: zero torque
this long after it took the last command; the command's age at that tick; when a fresh command
resumed), the arm at rest (the bag's ``/joint_states``, fault_bag_times), all against the
wall-clock instants of the faults (real-time stamps are wall clock). ``uptime`` is printed
beside every trial: real-time figures depend on the load and are reported (docs/results.md),
never asserted in a test.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from juggler_bringup import link_fault
from juggler_bringup.driver_stops import resumed_after, sim_stops, stop_report, wait_commanded
from juggler_bringup.fault_bag_times import (
    REST_FOR_S,
    REST_SPEED,
    BagTimes,
    at_rest_after,
    bag_times,
)
from juggler_bringup.fault_monitor import HELPER_RT_PRIORITY, FaultMonitor, first_after
from juggler_bringup.fault_run import JugglerRun
from juggler_bringup.launcher import isolated_ros_env
from juggler_bringup.netns_hosts import NetnsHosts

THREE_HOSTS = (
    "juggler_sim,stereo_camera;stereo_processor,ball_observer;mirror_law,torque_controller"
)
CONTROL_HOST = 2
#: sim seconds of the run before the first fault
FAULT_AT_S = 6.0
#: wall seconds a fault waits for a paddle strike first (the graph juggling), then goes anyway
JUGGLE_WAIT_S = 20.0
#: wall seconds after a link is back (or a node is back) before the balls are dropped again
RESET_AFTER_S = 0.5
#: new balls the monitor may spawn after drops, before a fault and after one
RESPAWNS = 5
#: wall seconds a trial waits for the next paddle strike after a fault
RESUME_WAIT_S = 30.0
#: wall seconds after that strike whose strikes and drops say whether it juggles again
JUGGLE_FOR_S = 10.0
#: a strike this soon after the previous one is the same ball dribbling on the paddle, not a
#: juggle (one_ball's flights between strikes last about 0.6 s)
MIN_FLIGHT_S = 0.3
LOSS_S = 8.0
#: sim seconds of the lockstep run under packet loss
LOCKSTEP_S = 4.0
RECORDED = ['/sim/impacts', '/diagnostics', '/joint_states']


def _ms(x: float | None) -> str:
    return '-' if x is None else f'{x * 1e3:.0f} ms'


def _uptime() -> str:
    """``uptime``'s line (the load beside every timing), and the machine's CPU count."""
    out = subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()
    return f'uptime: {out or os.getloadavg()}; {os.cpu_count()} CPUs'


def _priority(args: argparse.Namespace) -> list[str]:
    return ['--rt-priority', str(args.rt_priority)] if args.rt_priority else []


def _monitor(run: JugglerRun, args: argparse.Namespace, hosts: int = 0) -> FaultMonitor:
    """The run's fault monitor (fault_monitor), in its domain (over the bridge with hosts)."""
    env = isolated_ros_env(run.domain_id())
    if hosts:
        env = NetnsHosts(hosts, run.proc.pid).env(env)
    monitor = FaultMonitor(env, HELPER_RT_PRIORITY if args.rt_priority else 0,
                           run.log_dir / 'diagnostics.jsonl')
    if not monitor.wait_ready():
        monitor.close()
        raise RuntimeError('the fault monitor found no sim/reset_balls service')
    return monitor


def _juggling(monitor: FaultMonitor) -> bool:
    """Wait (up to ``JUGGLE_WAIT_S``) for a paddle strike from now: the fault comes mid-juggle."""
    return monitor.strike_after(time.time(), JUGGLE_WAIT_S) is not None


@dataclass
class Fault:
    kind: str
    start: float            # wall instants: the link down (or the kill) ...
    end: float              # ... and the link back (or the killed node back)
    reset: float | None     # the balls dropped again (the simulator's answer)
    strike: float | None    # the next paddle strike after ``end``
    balls: int              # new balls until then (the reset and the respawns after drops)
    #: strikes (all; those after a flight of ``MIN_FLIGHT_S`` or more) and drops of ball 0 in
    #: the ``JUGGLE_FOR_S`` from ``strike`` on
    strikes: int = 0
    juggles: int = 0
    drops: int = 0


def juggles(strikes: list[float]) -> int:
    """Strikes after a flight (``MIN_FLIGHT_S`` or more since the previous strike; the first
    counts)."""
    times = sorted(strikes)
    return sum(1 for i, t in enumerate(times) if i == 0 or t - times[i - 1] >= MIN_FLIGHT_S)


def _resume(monitor: FaultMonitor, kind: str, start: float, end: float) -> Fault:
    """After a fault: the balls dropped again, respawned after each drop, until a strike; then
    the strikes and drops of the ``JUGGLE_FOR_S`` after it."""
    reset = monitor.reset()
    monitor.respawn_on_drop(RESPAWNS)
    strike = monitor.strike_after(end, RESUME_WAIT_S)
    events = monitor.events
    balls = (reset is not None) + sum(1 for t in events.respawns
                                      if t > end and (strike is None or t < strike))
    fault = Fault(kind, start, end, reset, strike, balls)
    if strike is not None:
        time.sleep(max(0.0, strike + JUGGLE_FOR_S - time.time()))
        window = [t for t in events.strikes if strike <= t < strike + JUGGLE_FOR_S]
        fault.strikes, fault.juggles = len(window), juggles(window)
        fault.drops = sum(1 for t in events.drops if strike <= t < strike + JUGGLE_FOR_S)
    return fault


def _resume_line(f: Fault) -> str:
    return (f'next paddle strike {_ms(f.strike and f.strike - f.end)} after it (balls dropped '
            f'again {_ms(f.reset and f.reset - f.end)} after it; {f.balls} new ball(s) until '
            f'the strike); from that strike on, {f.strikes} strikes ({f.juggles} after a flight '
            f'of {MIN_FLIGHT_S:g} s or more) and {f.drops} drops in {JUGGLE_FOR_S:g} s')


def trial_cuts(args: argparse.Namespace) -> int:
    recovery = os.environ.get('JUGGLER_DDS_RECOVERY', 'fast')
    name = f'cuts-{recovery}'
    bag, logs = args.out / name, args.out / f'{name}_logs'
    duration = 600.0   # stopped after the last fault (a fault's own length varies with load)
    print(f'== {name}: cuts {args.cuts} s of host {CONTROL_HOST} (control), DDS recovery '
          f'{recovery}; {_uptime()}', flush=True)
    run = JugglerRun(['one_ball', '--realtime', '--hosts', args.hosts, '--duration',
                      str(duration), '--seed', str(args.seed), '--record', str(bag),
                      '--record-topics', *RECORDED, *_priority(args)], logs)
    faults: list[Fault] = []
    monitor = None
    try:
        monitor = _monitor(run, args, hosts=len(args.hosts.split(';')))
        monitor.respawn_on_drop(RESPAWNS)
        run.wait_sim(FAULT_AT_S)
        for seconds in args.cuts:
            juggling = _juggling(monitor)
            # cut while the arm is commanded: a stop already going on (a loaded machine's
            # late commands) would leave nothing to time
            commanded = wait_commanded(logs / 'juggler_sim.log')
            monitor.respawn_on_drop(0)   # no new ball while the arm cannot be commanded
            down, up = link_fault.cut(run.proc.pid, CONTROL_HOST, seconds)   # no start-up lag
            time.sleep(RESET_AFTER_S)
            kind = f'cut {seconds:g} s' + ('' if juggling else ' (no strike before it)') + \
                ('' if commanded else ' (arm stopped before)')
            faults.append(_resume(monitor, kind, down, up))
        if args.loss:
            _juggling(monitor)
            out = _link_fault('loss', str(run.proc.pid), str(CONTROL_HOST), str(args.loss),
                              str(LOSS_S))
            m = re.search(r'from ([\d.]+) to ([\d.]+)', out)
            print(f'  loss: {out.strip()}')
            start, end = float(m.group(1)), float(m.group(2))
            faults.append(Fault(f'{args.loss:g} % loss', start, end, None,
                                first_after(monitor.events.strikes, end), 0))
    finally:
        if monitor is not None:
            monitor.close()
        rc = run.stop()
        (args.out / f'{name}.out').write_text(run.text())
    print(f'  juggler run exited {rc}; {_uptime()}')
    stops, events = sim_stops(logs / 'juggler_sim.log'), monitor.events
    for f in faults:
        print(f'  {f.kind} (link down {f.end - f.start:.3f} s):')
        if f.kind.startswith('cut'):
            stop, text = stop_report(stops, f.start, f.end)
            print(f'    stop: {text}; the stop began {_ms(stop and stop.at - f.start)} after the '
                  f'link went down')
            resumed = resumed_after(stops, f.end)
            print(f'    fresh commands again {_ms(resumed and resumed - f.end)} after the link '
                  f'was back; {_resume_line(f)}')
        else:
            inside = [s for s in stops if f.start <= s.at <= f.end]
            strikes = [t for t in events.strikes if f.start <= t <= f.end]
            drops = [t for t in events.drops if f.start <= t <= f.end]
            before = [t for t in events.strikes if 2 * f.start - f.end <= t < f.start]
            print(f'    {len(inside)} zero-torque stops, {len(strikes)} strikes and {len(drops)} '
                  f'drops in {f.end - f.start:.1f} s (strikes in the same time before: '
                  f'{len(before)}); longest stop '
                  f'{_ms(max((s.resumed - s.at for s in inside if s.resumed), default=None))}')
    return 0 if all(f.strike is not None for f in faults) else 1


def _link_fault(*argv: str) -> str:
    done = subprocess.run([sys.executable, '-m', 'juggler_bringup.link_fault', *argv],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f'link_fault {" ".join(argv)} failed: {done.stderr[-2000:]}')
    return done.stdout


def trial_kill(args: argparse.Namespace, node: str, respawn: bool) -> int:
    name = f'kill-{node}-{"respawn" if respawn else "no-respawn"}'
    bag, logs = args.out / name, args.out / f'{name}_logs'
    duration = 600.0   # stopped once measured (or, without respawn, by the death itself)
    print(f'== {name}: kill -9 {node} at sim {FAULT_AT_S:g} s (or later, at a strike); '
          f'{_uptime()}', flush=True)
    run = JugglerRun(['one_ball', '--realtime', '--duration', str(duration), '--seed',
                      str(args.seed), '--record', str(bag), '--record-topics', *RECORDED,
                      *(['--respawn'] if respawn else []), *_priority(args)], logs)
    fault = back = monitor = None
    try:
        monitor = _monitor(run, args)
        monitor.respawn_on_drop(RESPAWNS)
        run.wait_sim(FAULT_AT_S)
        juggling = _juggling(monitor)
        wait_commanded(logs / 'juggler_sim.log', timeout=5.0)
        monitor.respawn_on_drop(0)
        os.kill(run.pid_of(node), signal.SIGKILL)
        killed = time.time()
        if respawn:
            back = run.respawned_at(node)
            time.sleep(2.0)   # the new process starts its node and discovers the graph
            # the next strike counts from the node's return: the ball in flight at the kill
            # may still be struck on the old plan before it
            fault = _resume(monitor, f'kill {node}' + ('' if juggling else
                                                       ' (no strike before it)'), killed,
                            back or killed)
    finally:
        if monitor is not None:
            monitor.close()
        rc = run.stop() if respawn else run.finish()
        (args.out / f'{name}.out').write_text(run.text())
    out = run.text()
    named = f'node {node} died (exit code -9)' in out
    print(f'  juggler run exited {rc}; it named the dead node: {named}; {_uptime()}')
    # a recorder (a normal process) beside a graph under SCHED_FIFO on a loaded machine may
    # not have opened its bag yet: then the arm's rest is not timed
    stops, times = sim_stops(logs / 'juggler_sim.log'), bag_times(bag) if bag.exists() else \
        BagTimes()
    stop, text = stop_report(stops, killed, killed + 5.0)
    print(f'  stop: {text}; began {_ms(stop and stop.at - killed)} after the kill')
    rest = at_rest_after(times.speeds, killed)
    print(f'  arm at rest (every joint < {REST_SPEED} rad/s for {REST_FOR_S} s) '
          f'{_ms(rest and rest - killed)} after the kill ({len(times.speeds)} joint states in '
          f'the bag)')
    if fault is not None:
        strike = fault.strike
        print(f'  {fault.kind}: started again {_ms(back and back - killed)} after the kill; '
              f'fresh commands {_ms((r := resumed_after(stops, fault.end)) and r - killed)} '
              f'after the kill; next paddle strike after the node was back '
              f'{_ms(strike and strike - killed)} after the kill; {_resume_line(fault)}')
    # with respawn the run is stopped by Ctrl-C (130) and must juggle again; without, the
    # death ends it (1)
    ok = (rc == 130 and fault.strike is not None) if respawn else rc == 1
    return 0 if ok and named else 1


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
          f'hosts with {args.loss:g} % loss each way on host {CONTROL_HOST}; {_uptime()}',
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
        print(f'  {name}: exited {rc}, real-time factor {_rtf(run.text()):.3f}; {_uptime()}'
              + (f'\n    {dropped}' if dropped else ''))
    (rc_a, _, a), (rc_b, _, b) = runs.values()
    same = a is not None and b is not None and a[0] == b[0] and np.array_equal(a[1], b[1])
    print(f'  ground truth identical: {same}'
          + (f' ({a[1].shape[1]} truth states, {len(a[0])} impacts)' if same else ''))
    return 0 if same else 1


def exp_faults(args: argparse.Namespace) -> int:
    if args.rt_priority:
        # this process times the cuts: as a normal process beside the real-time graph it
        # overslept a 0.5 s cut to 0.97 s (the link back late)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(HELPER_RT_PRIORITY))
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
    p.add_argument('--rt-priority', type=int, default=0, metavar='P',
                   help='the real-time runs\' `juggler run --rt-priority P` (0: none)')
    p.add_argument('--kill', nargs='+', default=['ball_observer', 'mirror_law',
                                                 'torque_controller'])

