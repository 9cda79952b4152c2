"""The rerun's player: feeds a bag's inputs to lockstep nodes the way the simulator paces them.

Lockstep nodes compute from their inputs' stamps (docs/architecture.md), and they never use an
input stamped later than the output they compute: a ball state for t_k comes from frames exposed
before t_k, a reference for t_k + reference_delay from states at t_k, a torque for t_k from the
joint state and reference at t_k. So every output stamped before s can be computed from inputs
stamped before s, and the feeder keeps the simulator's contract generalised: **before it
publishes an input stamped s it waits until the nodes under test have published every output the
bag recorded with a stamp before s.** For the torque controller that is exactly the simulator's
gate (``joint_states`` t_{k+1} only after ``joint_torque_cmd`` t_k: the controller keeps one
pending joint state); for the observer it bounds how far the joint states run ahead of the
frames. Inputs go out in stamp order (the bag's receive order within a stamp); ``/clock``
follows the input stamps at ``clock_rate`` (it only drives timers: no lockstep node computes
from it).

An output the nodes do not publish within ``stall_timeout`` (a what-if that changed what a node
publishes, a bag cut mid-chain) is given up, and its topic is no longer waited for: the rerun
then runs free on that topic and the comparison reports the missing stamps.
"""

from __future__ import annotations

import bisect
import heapq
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

from .bag_metadata import TopicInfo
from .bag_reader import BagReader
from .rerun_compare import StampedMessages, header_stamp_ns
from .ros_bag_support import message_class, publisher_qos, subscription_qos

__all__ = ['FeedStats', 'RerunFeeder', 'inputs_in_stamp_order']

CLOCK_TOPIC = '/clock'
#: Sim seconds of receive time a message may lag its stamp in the bag; the reorder window.
REORDER_WINDOW_NS = 2_000_000_000
#: publisher depth of the inputs (images keep their recorded offer, 60)
INPUT_DEPTH = 50


def inputs_in_stamp_order(bag: Path, topics: Iterable[str],
                          window_ns: int = REORDER_WINDOW_NS) -> Iterator[tuple[int, str, bytes]]:
    """(stamp, topic, CDR) of ``topics`` in stamp order, the first message of each stamp only.

    The bag is in receive order, which is stamp order up to a little lag (receive times are the
    recorder's /clock); a heap over ``window_ns`` of receive time restores stamp order while
    holding only that much of the bag (images) in memory.
    """
    seen: dict[str, set[int]] = {t: set() for t in topics}
    heap: list[tuple[int, int, str, bytes]] = []
    order = 0
    with BagReader(bag) as reader:
        for message in reader.messages(list(seen)):
            stamp = header_stamp_ns(message.data)
            if stamp in seen[message.topic]:
                continue    # a resend (the simulator repeats its newest message after 3 s)
            seen[message.topic].add(stamp)
            heapq.heappush(heap, (stamp, order, message.topic, message.data))
            order += 1
            while heap and heap[0][0] < message.log_time_ns - window_ns:
                stamp, _, topic, data = heapq.heappop(heap)
                yield stamp, topic, data
    while heap:
        stamp, _, topic, data = heapq.heappop(heap)
        yield stamp, topic, data


@dataclass
class FeedStats:
    published: dict[str, int] = field(default_factory=dict)
    clock_messages: int = 0
    waits: int = 0                   # inputs that had to wait for an output
    given_up: dict[str, int] = field(default_factory=dict)   # outputs not waited for any more
    out_of_order: int = 0            # inputs that came later than a larger stamp (window too small)
    wall_seconds: float = 0.0


class RerunFeeder(Node):
    """Publishers for the inputs, raw subscriptions for the outputs, and the pacing between."""

    def __init__(self, inputs: Mapping[str, TopicInfo], outputs: Mapping[str, TopicInfo],
                 expected: Mapping[str, Iterable[int]], *, node_name: str = 'juggler_rerun',
                 **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        self.received: dict[str, StampedMessages] = {t: {} for t in outputs}
        self._arrivals = 0
        self._cond = threading.Condition()
        # (stamp, topic) of every recorded output, in stamp order: what the feeder waits for
        self._expected = sorted((s, t) for t, stamps in expected.items() for s in stamps)
        self._expected_stamps = [s for s, _ in self._expected]
        self._next = 0
        self._ignored: set[str] = set()
        self.input_publishers = {
            name: self.create_publisher(message_class(info.type), name,
                                        publisher_qos(info.offered_qos_profiles, INPUT_DEPTH))
            for name, info in inputs.items()}
        self.clock_publisher = self.create_publisher(Clock, CLOCK_TOPIC, QoSProfile(depth=100))
        self.output_subscriptions = [
            self.create_subscription(message_class(info.type), name, self._on_output(name),
                                     subscription_qos(info.offered_qos_profiles), raw=True)
            for name, info in outputs.items()]

    def _on_output(self, topic: str) -> Any:
        table = self.received[topic]

        def callback(data: bytes) -> None:
            stamp = header_stamp_ns(data)
            with self._cond:
                if stamp not in table:
                    table[stamp] = data
                self._arrivals += 1
                self._cond.notify_all()
        return callback

    # -- matching ----------------------------------------------------------------------------
    def matched(self) -> bool:
        """Every input has as many matched readers as the graph has subscribers (but us)."""
        for name, pub in self.input_publishers.items():
            wanted = self.count_subscribers(name)
            if wanted == 0 or pub.get_subscription_count() < wanted:
                return False
        return all(self.count_publishers(s.topic_name) > 0 for s in self.output_subscriptions)

    # -- pacing ------------------------------------------------------------------------------
    def _await_outputs_before(self, stamp: float, stall_timeout: float, stats: FeedStats,
                              at_end: bool = False) -> None:
        """Block until every recorded output stamped before ``stamp`` has been republished."""
        end = bisect.bisect_left(self._expected_stamps, stamp)
        waited = False
        with self._cond:
            while self._next < end:
                s, topic = self._expected[self._next]
                if topic in self._ignored or s in self.received[topic]:
                    self._next += 1
                    continue
                waited = True
                arrivals = self._arrivals
                self._cond.wait_for(lambda: self._arrivals != arrivals, stall_timeout)
                if self._arrivals == arrivals:   # nothing at all arrived: the node will not
                    self._ignored.add(topic)
                    if at_end:   # the bag's last outputs of a chain cut by the recorder's stop
                        continue
                    stats.given_up[topic] = stats.given_up.get(topic, 0) + 1
                    self.get_logger().info(
                        f'{topic} stamped {s * 1e-9:.4f} s did not come within {stall_timeout} '
                        f's; not waiting for {topic} any more (at the end of a bag: its inputs '
                        f'were not recorded; the comparison counts what is missing)')
        if waited:
            stats.waits += 1

    def feed(self, messages: Iterable[tuple[int, str, bytes]], *, clock_rate: float = 50.0,
             stall_timeout: float = 5.0, final_timeout: float = 3.0,
             stop: threading.Event | None = None) -> FeedStats:
        """Publish ``messages`` (stamp order) paced by the outputs; returns the counts."""
        stats = FeedStats(published={t: 0 for t in self.input_publishers})
        clock_period = int(1e9 / clock_rate)
        last_clock: int | None = None
        last_stamp = -1
        wall0 = time.monotonic()
        for stamp, topic, data in messages:
            if stop is not None and stop.is_set():
                break
            if stamp < last_stamp:
                stats.out_of_order += 1
            last_stamp = max(last_stamp, stamp)
            self._await_outputs_before(stamp, stall_timeout, stats)
            if last_clock is None or stamp - last_clock >= clock_period:
                last_clock = stamp
                self.clock_publisher.publish(Clock(clock=Time(
                    sec=last_clock // 10**9, nanosec=last_clock % 10**9)))
                stats.clock_messages += 1
            self.input_publishers[topic].publish(data)
            stats.published[topic] += 1
        # the tail: outputs of the last inputs (a bag cut mid-chain has some that never come)
        self._await_outputs_before(float('inf'), final_timeout, stats, at_end=True)
        stats.wall_seconds = time.monotonic() - wall0
        return stats
