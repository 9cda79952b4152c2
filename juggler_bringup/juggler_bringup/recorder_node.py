"""``recorder``: record topics of the graph to a rosbag2 MCAP bag (our ``ros2 bag record``).

Run::

    recorder --ros-args -p bag_dir:=runs/run1 -p all:=true [-p use_sim_time:=true]
    recorder --ros-args -p bag_dir:=runs/run1 -p "topics:=[/sim/ball_truth, /sim/impacts]"

Parameters: ``bag_dir`` (default ``rosbag2_<date>-<time>``), ``topics`` (list), ``all``
(record every topic, default true when ``topics`` is empty), ``exclude`` (list),
``discovery_period`` (s), ``custom_data`` (list of ``key=value``), ``use_sim_time``,
``end_time`` (s, 0: none; stamped messages stamped later are not written) and ``drain_quiet``
(s: on SIGINT/SIGTERM, keep recording until no message came for this long, at most 30 s).

A stamped message identical to the one recorded last on its topic (a lockstep resend) and one
stamped after ``end_time`` are counted, not written (:mod:`juggler_bringup.recorded_stream`).

Subscriptions are raw (CDR bytes, never deserialized), reliable with a deep history when every
publisher is reliable, and created as topics appear (graph polled every ``discovery_period``).
Callbacks only stamp the message with the node clock (sim time under ``use_sim_time``, as
rosbag2 does) and put it on a queue; a dedicated thread writes the bag, so a slow disk or a
zstd chunk never blocks the executor. SIGINT/SIGTERM stop intake, drain the queue and close
the bag (summary + metadata.yaml).
"""

from __future__ import annotations

import queue
import sys
import threading
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any, Sequence

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from juggler_interfaces.dds_profile import ensure_fastdds_profile
from juggler_interfaces.node_main import init

from .bag_metadata import QosProfile
from .bag_writer import BagWriter
from .recorded_stream import StreamFilter, is_stamped
from .ros_bag_support import bag_qos_from_rclpy, message_class, subscription_qos

__all__ = ['Recorder', 'RecorderStats', 'main', 'record']

_STOP = object()
_STRINGS = Parameter.Type.STRING_ARRAY  # declared typed, without a default value


@dataclass
class RecorderStats:
    """Per-topic counts: received by callbacks, written to the bag; queue high-water mark."""


    received: dict[str, int]
    written: dict[str, int]
    max_queue: int
    left_out: dict[tuple[str, str], int]
    """(topic, 'repeat' | 'after_end') -> messages received but not written, by rule"""


class _BagThread(threading.Thread):
    """Owns the BagWriter; consumes ('topic', ...) and ('msg', ...) items in arrival order."""

    def __init__(self, writer: BagWriter) -> None:
        super().__init__(name='bag_writer', daemon=True)
        self.writer = writer
        self.items: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self.error: BaseException | None = None
        self.max_queue = 0

    def run(self) -> None:
        try:
            with self.writer:
                while True:
                    item = self.items.get()
                    if item is _STOP:
                        return
                    if item[0] == 'msg':
                        self.writer.write(item[1], item[2], item[3], item[4])
                        pending = self.items.qsize()
                        if pending > self.max_queue:
                            self.max_queue = pending
                    else:
                        self.writer.add_topic(item[1], item[2], item[3])
        except BaseException as exc:  # noqa: BLE001 - reported by stop()
            self.error = exc


class Recorder(Node):
    """The recorder node; composable (add it to any executor), or run it with :func:`record`."""

    def __init__(self, bag_dir: str | Path | None = None, topics: Sequence[str] = (),
                 all_topics: bool | None = None, *, node_name: str = 'recorder',
                 custom_data: dict[str, str] | None = None, **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        default_dir = f'rosbag2_{datetime.now():%Y_%m_%d-%H_%M_%S}'
        self.declare_parameter('bag_dir', str(bag_dir) if bag_dir else default_dir)
        self.declare_parameter('topics', list(topics) or _STRINGS)
        self.declare_parameter('all', bool(all_topics) if all_topics is not None else False)
        self.declare_parameter('exclude', _STRINGS)
        self.declare_parameter('discovery_period', 0.5)
        self.declare_parameter('custom_data', _STRINGS)
        self.declare_parameter('end_time', 0.0)
        self.declare_parameter('drain_quiet', 0.0)
        self.bag_dir = Path(self.get_parameter('bag_dir').value)
        self.wanted = set(self._strings('topics'))
        self.record_all = bool(self.get_parameter('all').value) or not self.wanted
        self.exclude = set(self._strings('exclude'))
        data = dict(custom_data or {})
        for pair in self._strings('custom_data'):
            key, sep, value = pair.partition('=')
            if not sep:
                raise ValueError(f'custom_data entry {pair!r} must be "key=value"')
            data[key] = value
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._thread = _BagThread(BagWriter(self.bag_dir, custom_data=data))
        self._thread.start()
        end_s = float(self.get_parameter('end_time').value)
        self.stream = StreamFilter(int(round(end_s * 1e9)) if end_s > 0 else None)
        self.drain_quiet = float(self.get_parameter('drain_quiet').value)
        self.received: dict[str, int] = {}
        self._subs: dict[str, Any] = {}
        self._warned: set[str] = set()
        # Steady clock: under use_sim_time a ROS-time timer would wait for /clock, which may
        # only start once the recorder has subscribed.
        self._timer = self.create_timer(
            float(self.get_parameter('discovery_period').value), self.discover,
            clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discover()
        self.get_logger().info(
            f'recording {"all topics" if self.record_all else sorted(self.wanted)} '
            f'to {self.bag_dir}')

    def _strings(self, name: str) -> list[str]:
        try:
            values = self.get_parameter(name).value
        except ParameterUninitializedException:
            return []
        return [v for v in values or [] if v]

    # -- discovery -------------------------------------------------------------------------
    def _selected(self, name: str) -> bool:
        if name in self.exclude:
            return False
        return self.record_all or name in self.wanted

    def discover(self) -> None:
        """Subscribe to every selected topic that has appeared since the last call."""
        for name, types in self.get_topic_names_and_types():
            if name in self._subs or not self._selected(name):
                continue
            if len(types) != 1:
                self._warn_once(name, f'topic {name} has {len(types)} types {types}; '
                                      'expected exactly one, not recording it')
                continue
            offered = [bag_qos_from_rclpy(info.qos_profile)
                       for info in self.get_publishers_info_by_topic(name)]
            if not offered:
                continue  # only subscribers so far: wait for a publisher to learn its QoS
            self._subscribe(name, types[0], offered)

    def _subscribe(self, name: str, type_name: str, offered: list[QosProfile]) -> None:
        try:
            cls = message_class(type_name)
        except LookupError as exc:
            self._warn_once(name, f'not recording {name}: {exc}')
            return
        self._thread.items.put(('topic', name, type_name, offered))
        self.stream.add_topic(name, is_stamped(cls.get_fields_and_field_types().values()))
        self.received[name] = 0
        self._subs[name] = self.create_subscription(
            cls, name, self._callback_for(name), subscription_qos(offered), raw=True)
        self.get_logger().info(f'subscribed to {name} [{type_name}]')

    def _callback_for(self, topic: str) -> Any:
        put = self._thread.items.put
        received = self.received
        clock = self.get_clock()
        sim_time = self._sim_time
        keep = self.stream.keep

        def callback(data: bytes, info: dict[str, int]) -> None:
            received[topic] += 1
            if not keep(topic, data):
                return
            sent = info.get('source_timestamp', 0)
            stamp = info.get('received_timestamp', 0)
            if sim_time or not stamp:
                stamp = clock.now().nanoseconds
                sent = stamp if sim_time else sent
            put(('msg', topic, data, stamp, sent or stamp))

        return callback

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    # -- shutdown --------------------------------------------------------------------------
    def stop(self) -> RecorderStats:
        """Stop intake, write what is queued, close the bag. Safe to call twice."""
        self._timer.cancel()
        for sub in self._subs.values():
            self.destroy_subscription(sub)
        self._subs = {}
        if self._thread.is_alive():
            self._thread.items.put(_STOP)
            self._thread.join()
        if self._thread.error is not None:
            raise RuntimeError(f'writing {self.bag_dir} failed: {self._thread.error!r}') \
                from self._thread.error
        written = {n: t.message_count for n, t in self._thread.writer.topics.items()}
        return RecorderStats(dict(self.received), written, self._thread.max_queue,
                             dict(self.stream.dropped))


def _run(node: Recorder, stop: threading.Event, duration: float | None) -> RecorderStats:
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    end = None if duration is None else time.monotonic() + duration
    try:
        while not stop.is_set() and rclpy.ok() and (end is None or time.monotonic() < end):
            executor.spin_once(timeout_sec=0.1)
        if stop.is_set() and node.drain_quiet > 0:
            _drain(executor, node)
    finally:
        stats = node.stop()
        executor.remove_node(node)
    left_out = {t: 0 for t in stats.received}
    for (t, _), n in stats.left_out.items():
        left_out[t] += n
    lost = {t: n - left_out[t] - stats.written.get(t, 0) for t, n in stats.received.items()
            if n - left_out[t] != stats.written.get(t, 0)}
    node.get_logger().info(
        f'closed {node.bag_dir}: {sum(stats.written.values())} messages on '
        f'{len(stats.written)} topics, queue high-water {stats.max_queue}, not written by '
        f'rule: {node.stream.summary()}' + (f', NOT WRITTEN {lost}' if lost else ''))
    return stats


def _drain(executor: SingleThreadedExecutor, node: Recorder, max_s: float = 30.0) -> None:
    """Keep recording after a stop request until ``drain_quiet`` s pass without a message.

    ``juggler run`` stops the recorder before the graph once the simulator has ended at its
    last tick: what the nodes still publish for stamps up to it (the last frames' ball states,
    the last command) is in flight then, and goes into the bag instead of depending on how far
    the load let it get.
    """
    deadline = time.monotonic() + max_s
    total, quiet_since = sum(node.received.values()), time.monotonic()
    while rclpy.ok() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        now_total = sum(node.received.values())
        if now_total != total:
            total, quiet_since = now_total, time.monotonic()
        elif time.monotonic() - quiet_since >= node.drain_quiet:
            return


def record(bag_dir: str | Path, topics: Sequence[str] = (), *, all_topics: bool | None = None,
           use_sim_time: bool = False, duration: float | None = None,
           custom_data: dict[str, str] | None = None,
           stop_event: threading.Event | None = None) -> RecorderStats:
    """Record until ``duration`` s pass or ``stop_event`` is set; returns the counts.

    Needs ``rclpy.init()`` done by the caller (``main`` does it).
    """
    node = Recorder(bag_dir, topics, all_topics, custom_data=custom_data,
                    parameter_overrides=[Parameter('use_sim_time', value=use_sim_time)])
    try:
        return _run(node, stop_event or threading.Event(), duration)
    finally:
        node.destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point: ``recorder --ros-args -p bag_dir:=... -p all:=true``."""
    ensure_fastdds_profile()
    stop = init(args if args is not None else sys.argv)
    try:
        node = Recorder()
        _run(node, stop, None)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
