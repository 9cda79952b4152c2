"""The launcher's own small node: sim time, real-time factor and impacts for the progress line."""

from __future__ import annotations

import threading
import time
from collections import Counter

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from juggler_interfaces import qos, topics
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import ImpactEvent


class RunMonitor(Node):
    def __init__(self, context: rclpy.Context | None = None) -> None:
        super().__init__('juggler_run_monitor', context=context)
        self.sim_ns = 0
        self.impacts: Counter[str] = Counter()
        self._t0_wall = time.monotonic()
        self._first_sim_ns: int | None = None
        self._first_wall: float | None = None
        self.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)
        self.create_subscription(ImpactEvent, topics.SIM_IMPACTS, self._on_impact, qos.EVENTS)
        # Real time has no /clock: the simulator's time since start comes with its diagnostics.
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics,
                                 qos.EVENTS)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.rsplit('/', 1)[-1] != 'juggler_sim':
                continue
            for kv in status.values:
                if kv.key == 'sim_time':
                    sim_ns = int(float(kv.value) * 1e9)
                    if sim_ns > self.sim_ns:
                        self._set_sim_ns(sim_ns)

    def _on_clock(self, msg: Clock) -> None:
        self._set_sim_ns(to_ns(msg.clock))

    def _set_sim_ns(self, sim_ns: int) -> None:
        self.sim_ns = sim_ns
        if self._first_sim_ns is None:
            self._first_sim_ns, self._first_wall = self.sim_ns, time.monotonic()

    def _on_impact(self, msg: ImpactEvent) -> None:
        self.impacts[msg.body] += 1

    @property
    def sim_time(self) -> float:
        return self.sim_ns * 1e-9

    def real_time_factor(self) -> float:
        if self._first_sim_ns is None:
            return 0.0
        wall = time.monotonic() - self._first_wall
        return (self.sim_ns - self._first_sim_ns) * 1e-9 / wall if wall > 0 else 0.0

    def progress(self) -> str:
        hits = ', '.join(f'{k} {v}' for k, v in sorted(self.impacts.items())) or 'none'
        return (f'sim time {self.sim_time:8.2f} s | real-time factor '
                f'{self.real_time_factor():5.2f} | impacts: {hits}')


class MonitorThread:
    """rclpy context + monitor node spun on a daemon thread."""

    def __init__(self) -> None:
        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self._executor = SingleThreadedExecutor(context=self._context)
        self.node = RunMonitor(self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # context shut down while spinning
            pass

    def close(self) -> None:
        # Shut the context down first: spin() then returns on its own thread, which we join
        # before anything is destroyed (destroying under a spinning executor aborts).
        rclpy.shutdown(context=self._context)
        self._thread.join(timeout=2.0)
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
