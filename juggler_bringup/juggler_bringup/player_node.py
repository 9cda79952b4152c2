"""``player``: replay a rosbag2 MCAP bag (our ``ros2 bag play``).

Run::

    player runs/run1 [--rate 0.5] [--clock [HZ]] [--topics /sim/ball_truth /ball/states]
                     [--delay S] [--wait-for-subscribers S] [--ros-args ...]

Messages are republished as the recorded CDR bytes, in receive-time order, spaced as recorded
(divided by ``--rate``), each topic with QoS adapted from the recorded offers (reliable /
transient local only if every recorded publisher was). ``--clock`` publishes
``rosgraph_msgs/Clock`` from the bag's receive times (at most HZ per bag second, default 100;
0 = before every message) and does not replay a recorded ``/clock`` topic.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import rclpy
from builtin_interfaces.msg import Time
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from juggler_interfaces.dds_profile import ensure_fastdds_profile

from .bag_reader import BagReader
from .ros_bag_support import message_class, publisher_qos, wait_until

__all__ = ['PlayStats', 'Player', 'main', 'replay']

CLOCK_TOPIC = '/clock'


@dataclass
class PlayStats:
    """How many messages were published per topic, and how long it took (wall seconds)."""

    published: dict[str, int] = field(default_factory=dict)
    clock_messages: int = 0
    wall_seconds: float = 0.0


class Player(Node):
    """Holds one publisher per replayed topic; :meth:`play` replays the bag from this thread."""

    def __init__(self, bag_dir: str | Path, *, topics: Sequence[str] | None = None,
                 clock: bool = False, node_name: str = 'player', **node_kwargs: Any) -> None:
        super().__init__(node_name, **node_kwargs)
        self.bag_dir = Path(bag_dir)
        self.clock = clock
        with BagReader(self.bag_dir) as reader:
            available = reader.topics
        selected = list(available) if not topics else list(topics)
        unknown = sorted(set(selected) - set(available))
        if unknown:
            raise ValueError(f'topics {unknown} are not in {self.bag_dir}; '
                             f'it has {sorted(available)}')
        if clock and CLOCK_TOPIC in selected:
            selected.remove(CLOCK_TOPIC)
        self.topics = selected
        self.publishers_by_topic = {
            name: self.create_publisher(message_class(available[name].type), name,
                                        publisher_qos(available[name].offered_qos_profiles))
            for name in selected
        }
        self.clock_publisher = self.create_publisher(
            Clock, CLOCK_TOPIC, QoSProfile(depth=100)) if clock else None

    def wait_for_subscribers(self, timeout: float) -> bool:
        """Wait until every replayed topic has a matched subscription (or ``timeout`` s)."""
        return wait_until(lambda: all(p.get_subscription_count() > 0
                                      for p in self.publishers_by_topic.values()), timeout)

    def play(self, rate: float = 1.0, clock_rate: float = 100.0,
             stop_event: threading.Event | None = None) -> PlayStats:
        """Replay once, blocking; ``rate`` 2.0 plays twice as fast."""
        if rate <= 0:
            raise ValueError(f'rate must be > 0, got {rate}')
        stop = stop_event or threading.Event()
        stats = PlayStats(published={name: 0 for name in self.topics})
        clock_period = int(1e9 / clock_rate) if clock_rate > 0 else 0
        last_clock: int | None = None
        wall_start = time.monotonic()
        with BagReader(self.bag_dir) as reader:
            bag_start: int | None = None
            for message in reader.messages(self.topics):
                if stop.is_set():
                    break
                if bag_start is None:
                    bag_start = message.log_time_ns
                due = wall_start + (message.log_time_ns - bag_start) / 1e9 / rate
                delay = due - time.monotonic()
                if delay > 0 and stop.wait(delay):
                    break
                if self.clock_publisher is not None and (
                        last_clock is None or message.log_time_ns - last_clock >= clock_period):
                    last_clock = message.log_time_ns
                    self.clock_publisher.publish(Clock(clock=Time(
                        sec=last_clock // 10**9, nanosec=last_clock % 10**9)))
                    stats.clock_messages += 1
                self.publishers_by_topic[message.topic].publish(message.data)
                stats.published[message.topic] += 1
        stats.wall_seconds = time.monotonic() - wall_start
        return stats


def replay(bag_dir: str | Path, rate: float = 1.0, clock: bool = False,
           topics: Sequence[str] | None = None, *, clock_rate: float = 100.0,
           wait_for_subscribers: float = 0.0, linger: float = 0.5,
           stop_event: threading.Event | None = None) -> PlayStats:
    """Replay ``bag_dir`` once (needs ``rclpy.init()`` done by the caller).

    ``wait_for_subscribers`` s at most are spent waiting for every topic to be matched;
    ``linger`` s are waited after the last message so reliable repairs can complete.
    """
    node = Player(bag_dir, topics=topics, clock=clock)
    try:
        if wait_for_subscribers > 0:
            if node.wait_for_subscribers(wait_for_subscribers):
                time.sleep(0.3)  # the subscriber side of the match may complete a little later
            else:
                node.get_logger().warning(
                    f'not every topic had a subscriber after {wait_for_subscribers} s; playing')
        stats = node.play(rate=rate, clock_rate=clock_rate, stop_event=stop_event)
        time.sleep(linger)
        return stats
    finally:
        node.destroy_node()


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='player', description=__doc__.splitlines()[0])
    parser.add_argument('bag', help='bag folder (with metadata.yaml) or .mcap file')
    parser.add_argument('--rate', type=float, default=1.0, help='playback speed factor')
    parser.add_argument('--clock', nargs='?', type=float, const=100.0, default=None,
                        metavar='HZ', help='publish /clock from bag time (default 100 Hz)')
    parser.add_argument('--topics', nargs='+', default=None, help='only these topics')
    parser.add_argument('--delay', type=float, default=0.0, help='seconds to wait first')
    parser.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='S',
                        help='wait up to S seconds until every topic has a subscriber')
    return parser.parse_args(argv)


def main(args: list[str] | None = None) -> int:
    """Entry point: ``player BAG [--rate R] [--clock [HZ]] [--topics T ...]``."""
    argv = list(sys.argv if args is None else args)
    options = _parse(remove_ros_args(argv)[1:])
    ensure_fastdds_profile()
    rclpy.init(args=argv)
    try:
        time.sleep(options.delay)
        stats = replay(options.bag, rate=options.rate, clock=options.clock is not None,
                       topics=options.topics,
                       clock_rate=100.0 if options.clock is None else options.clock,
                       wait_for_subscribers=options.wait_for_subscribers)
        print(f'published {sum(stats.published.values())} messages in '
              f'{stats.wall_seconds:.2f} s: {stats.published}', flush=True)
    except KeyboardInterrupt:
        return 130
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
