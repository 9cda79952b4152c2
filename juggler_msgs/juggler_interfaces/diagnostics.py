"""Counters every node keeps (inputs, outputs, rejections by reason), published on /diagnostics."""

from __future__ import annotations

import time
from collections import Counter
from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from juggler_interfaces import qos, topics
from juggler_interfaces.frame_age import FrameAge

#: a rejection reason is logged at most once per this many seconds (every one is counted)
LOG_PERIOD_S = 1.0


class NodeDiagnostics:
    """Counts events and rejected inputs; logs each rejection (throttled) and publishes at 1 Hz.

    A node calls :meth:`reject` for every bad input with what was wrong, keeps running, and the
    count is visible on ``/diagnostics`` (and in a bag).
    """

    def __init__(self, node: Node, period_s: float = 1.0) -> None:
        self._node = node
        self.counts: Counter[str] = Counter()
        self.rejected: Counter[str] = Counter()
        self._logged: dict[str, float] = {}     # reason -> monotonic time it was last logged
        # The process's CPU seconds (all threads): CPU per node from a bag, in any time mode.
        self._gauges: dict[str, Callable[[], str]] = {'cpu_s': lambda: f'{time.process_time():.3f}'}
        self._pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.EVENTS)
        self._timer = node.create_timer(period_s, self.publish)

    def count(self, key: str, n: int = 1) -> None:
        self.counts[key] += n

    def add_gauge(self, key: str, read: Callable[[], str]) -> None:
        """A value read when the status is published (e.g. the simulator's time since start)."""
        self._gauges[key] = read

    def frame_age(self, point: str) -> FrameAge:
        """A frame-age count (juggler_interfaces.frame_age) shown as the gauge
        ``age_ms/<point>``: where in this node a frame is, and how long after its exposure."""
        age = FrameAge()
        self.add_gauge(f'age_ms/{point}', age.summary)
        return age

    def reject(self, reason: str, detail: str) -> None:
        """Record a rejected input: ``reason`` is a short key, ``detail`` the full explanation.

        Logged at most once per ``LOG_PERIOD_S`` per reason, throttled here rather than by
        rclpy's ``throttle_duration_sec``: rclpy finds its caller's source line (inspect, a
        stat of every path component) on every call, throttled or not, so a stream of
        rejections (a fuzzer, a repeated input) cost more than the node's own work
        (docs/results.md, issue 11).
        """
        self.rejected[reason] += 1
        now = time.monotonic()
        if now - self._logged.get(reason, -LOG_PERIOD_S) < LOG_PERIOD_S:
            return
        self._logged[reason] = now
        self._node.get_logger().error(
            f'rejected input ({reason}, {self.rejected[reason]} so far): {detail}')

    def status(self) -> DiagnosticStatus:
        level = DiagnosticStatus.WARN if self.rejected else DiagnosticStatus.OK
        values = [KeyValue(key=k, value=str(v)) for k, v in sorted(self.counts.items())]
        values += [KeyValue(key=k, value=read()) for k, read in self._gauges.items()]
        values += [KeyValue(key=f'rejected/{k}', value=str(v))
                   for k, v in sorted(self.rejected.items())]
        message = (f'{sum(self.rejected.values())} inputs rejected' if self.rejected else 'ok')
        return DiagnosticStatus(level=level, name=self._node.get_fully_qualified_name(),
                                message=message, hardware_id='', values=values)

    def publish(self) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        msg.status.append(self.status())
        self._pub.publish(msg)
