"""The fault experiment's eyes and hands in a run's domain: paddle strikes, drops, new balls.

A helper process (``python -m juggler_bringup.fault_monitor``; :class:`FaultMonitor` starts and
talks to it over its stdin/stdout) that subscribes to ``/sim/impacts`` and calls the simulator's
``sim/reset_balls``. It reports every strike and every drop of ball 0 with its stamp (wall clock
in real time), drops the balls again on request, and, once told to, respawns ball 0 after each
drop (at most a given number of times), so a graph that lost its ball to a fault can show that
it juggles again: "a new ball may be spawned" (issue 14).

Why a process of its own, and why it may run under SCHED_FIFO: the graph under
``--rt-priority`` takes up to the kernel's RT limit (95 % of each core), and a normal process
beside it (the recorder at nice -10 among the other users' load) was measured to take 50 s to
discover the graph and to answer a reset a minute late. Its work is a few messages a second,
so it runs one step above every normal process and below the whole graph.

With ``--diagnostics FILE`` it also writes every ``/diagnostics`` status it hears to FILE, one
JSON object a line (``t``: the stamp, wall clock; ``node``; ``values``: the node's counters): the
per-node counters around a fault even when the recorder (a normal process) cannot keep up.

Lines it prints: ``ready`` (the service found), ``strike T``, ``drop T``, ``reset ok T`` /
``reset failed`` (answer to ``reset``), ``respawned ok T`` (after a drop, while respawning is
on).
Lines it reads: ``reset``, ``respawn N`` (respawn after the next N drops; 0: off).
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

#: SCHED_FIFO priority of the helper beside a graph under --rt-priority (above normal processes)
HELPER_RT_PRIORITY = 1
#: seconds the helper waits for the simulator's reset service
SERVICE_WAIT_S = 120.0


@dataclass
class MonitorEvents:
    """What the helper reported, as wall-clock instants (real-time stamps are wall clock)."""

    strikes: list[float] = field(default_factory=list)
    drops: list[float] = field(default_factory=list)
    respawns: list[float] = field(default_factory=list)

    def take(self, line: str) -> str | None:
        """Record one ``strike``/``drop``/``respawned`` line; other lines are returned."""
        words = line.split()
        target = {'strike': self.strikes, 'drop': self.drops, 'respawned': self.respawns}
        if words and words[0] in target:
            if words[-1] != 'failed':
                target[words[0]].append(float(words[-1]))
            return None
        return line.strip()


class FaultMonitor:
    """The helper process, from the experiment's side."""

    def __init__(self, env: dict[str, str], rt_priority: int = 0,
                 diagnostics: Path | None = None) -> None:
        def before_exec() -> None:
            if rt_priority > 0:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))
        self.events = MonitorEvents()
        if diagnostics is not None:
            diagnostics.parent.mkdir(parents=True, exist_ok=True)
        self._answers: queue.Queue[str] = queue.Queue()
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'juggler_bringup.fault_monitor',
             *(['--diagnostics', str(diagnostics)] if diagnostics else [])], env=env,
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, preexec_fn=before_exec)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            other = self.events.take(line)
            if other:
                self._answers.put(other)

    def _send(self, line: str) -> None:
        self.proc.stdin.write(line + '\n')
        self.proc.stdin.flush()

    def _answer(self, prefix: str, timeout: float) -> str | None:
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            try:
                line = self._answers.get(timeout=left)
            except queue.Empty:
                break
            if line.startswith(prefix):
                return line
        return None

    def wait_ready(self, timeout: float = SERVICE_WAIT_S) -> bool:
        return self._answer('ready', timeout) is not None

    def reset(self, timeout: float = 30.0) -> float | None:
        """Drop the balls again now; the wall instant the simulator answered (None: it did not
        within ``timeout``)."""
        self._send('reset')
        answer = self._answer('reset', timeout)
        return float(answer.split()[2]) if answer and answer.startswith('reset ok') else None

    def respawn_on_drop(self, times: int) -> None:
        self._send(f'respawn {times}')

    def strike_after(self, t: float, timeout: float) -> float | None:
        """Wait up to ``timeout`` s for a strike after wall instant ``t``; its instant."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if (s := first_after(self.events.strikes, t)) is not None:
                return s
            time.sleep(0.05)
        return first_after(self.events.strikes, t)

    def close(self, timeout: float = 30.0) -> None:
        """End the helper (stdin closed); killed if it does not end within ``timeout``."""
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=timeout)
            except (subprocess.TimeoutExpired, BrokenPipeError):
                self.proc.kill()
                self.proc.wait(timeout=10)
        self._reader.join(timeout=5)


def first_after(times: list[float], t: float) -> float | None:
    return next((x for x in sorted(times) if x > t), None)


class DropCounter:
    """Ball 0's drops from its impact bodies (scoring.is_drop), and a respawn budget.

    Between a reset's request and its answer the old ball's contacts (it may still bounce on
    the floor) are not drops; the new ball's contacts start a sequence of their own, so a new
    ball that falls straight to the floor is a drop too."""

    def __init__(self) -> None:
        self.previous: str | None = None
        self.respawns_left = 0
        self.waiting = False   # a reset requested, not answered yet

    def impact(self, body: str) -> tuple[bool, bool, bool]:
        """(strike, drop, respawn now) for ball 0's next impact."""
        from juggler_bringup.scoring import is_drop, is_strike
        if self.waiting:
            return is_strike(body), False, False
        drop = is_drop(self.previous, body)
        self.previous = body
        respawn = drop and self.respawns_left > 0
        if respawn:
            self.respawns_left -= 1
            self.waiting = True
        return is_strike(body), drop, respawn

    def new_ball(self) -> None:
        """The simulator answered a reset: the balls are new."""
        self.previous, self.waiting = None, False


def diagnostics_line(stamp_s: float, node: str, values: dict[str, str]) -> str:
    return json.dumps({'t': round(stamp_s, 4), 'node': node, 'values': values})


def read_diagnostics(path: Path) -> list[dict]:
    """The statuses a monitor wrote with ``--diagnostics``, in the order heard."""
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _main(argv: list[str]) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from juggler_interfaces import qos, topics
    from juggler_interfaces.stamps import to_ns
    from juggler_msgs.msg import ImpactEvent
    from juggler_msgs.srv import ResetBalls
    rclpy.init()
    node = rclpy.create_node('fault_monitor')
    client = node.create_client(ResetBalls, topics.SIM_RESET_BALLS)
    counter = DropCounter()
    commands: queue.Queue[str | None] = queue.Queue()

    def say(line: str) -> None:
        print(line, flush=True)

    def answered(future, what: str) -> None:
        counter.new_ball()
        ok = future.result() is not None and future.result().success
        say(f'{what} ok {time.time():.3f}' if ok else f'{what} failed')

    def reset(what: str) -> None:
        counter.waiting = True
        client.call_async(ResetBalls.Request(respawn=True)).add_done_callback(
            lambda f: answered(f, what))

    def on_impact(msg: ImpactEvent) -> None:
        if msg.ball_id != 0:
            return
        strike, drop, respawn = counter.impact(str(msg.body))
        t = to_ns(msg.header.stamp) * 1e-9
        if strike:
            say(f'strike {t:.4f}')
        if drop:
            say(f'drop {t:.4f}')
        if respawn:
            reset('respawned')

    def on_timer() -> None:
        while not commands.empty():
            line = commands.get()
            if line is None:
                raise SystemExit(0)
            if line == 'reset':
                reset('reset')
            elif line.startswith('respawn '):
                counter.respawns_left = int(line.split()[1])

    def read_stdin() -> None:
        for line in sys.stdin:
            commands.put(line.strip())
        commands.put(None)

    node.create_subscription(ImpactEvent, topics.SIM_IMPACTS, on_impact, qos.EVENTS)
    if argv[:1] == ['--diagnostics']:
        out = open(argv[1], 'a', buffering=1)

        def on_diagnostics(msg: DiagnosticArray) -> None:
            for status in msg.status:
                out.write(diagnostics_line(to_ns(msg.header.stamp) * 1e-9, status.name,
                                           {kv.key: kv.value for kv in status.values}) + '\n')
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diagnostics,
                                 qos.EVENTS)
    if not client.wait_for_service(timeout_sec=SERVICE_WAIT_S):
        say('no reset service')
        return 1
    say('ready')
    threading.Thread(target=read_stdin, daemon=True).start()
    node.create_timer(0.02, on_timer)
    try:
        rclpy.spin(node)
    except SystemExit:
        pass
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(_main(sys.argv[1:]))
