"""How fast one DDS stream recovers after a cut link, with and without the recovery profile.

    sudo python -m juggler_bringup.dds_recovery_probe [--cut 3] [--trials 3]

Two hosts (network namespaces, :mod:`netns_hosts`): a publisher of ``/joint_states`` at 500 Hz
(the graph's SENSOR QoS: reliable, keep-last 1000) on one, a subscriber on the other. The
subscriber's link is cut for ``--cut`` seconds (``--method link``: the veth down;
``drop``: every packet dropped, the interface up); then, from the instant the link is back: the
first sample delivered at all, and the first *fresh* one (stamped less than ``FRESH_S`` before
it arrived: what a driver with a 20 ms command timeout could use). Each trial runs once with
``JUGGLER_DDS_RECOVERY=fast`` (juggler_interfaces.dds_profile) and once with ``default``
(Fast DDS's own timing), alternating, so both see the same machine load. Two small processes,
not the graph: the figure is DDS's, not the graph's CPU budget's.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

from juggler_bringup.launcher import free_domain_id, isolated_ros_env
from juggler_bringup.link_fault import cut, loss
from juggler_bringup.netns_hosts import NetnsHosts
from juggler_interfaces.dds_profile import RECOVERY_ENV

FRESH_S = 0.02
RATE_HZ = 500.0


def _publish(seconds: float) -> int:
    import rclpy
    from sensor_msgs.msg import JointState

    from juggler_interfaces import qos
    rclpy.init()
    node = rclpy.create_node('probe_publisher')
    pub = node.create_publisher(JointState, '/joint_states', qos.SENSOR)
    msg = JointState(name=['joint1'], position=[0.0])
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)
        time.sleep(1.0 / RATE_HZ)
    rclpy.shutdown()
    return 0


def _subscribe(seconds: float) -> int:
    """Prints ``stamp arrival`` (wall s) per sample, for the parent to read."""
    import rclpy
    from sensor_msgs.msg import JointState

    from juggler_interfaces import qos
    rclpy.init()
    node = rclpy.create_node('probe_subscriber')
    out = []

    def on(msg: JointState) -> None:
        out.append(f'{msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9:.6f} '
                   f'{time.time():.6f}')
    node.create_subscription(JointState, '/joint_states', on, qos.SENSOR)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    print('\n'.join(out), flush=True)
    rclpy.shutdown()
    return 0


def trial(recovery: str, cut_s: float, method: str = 'link', before_s: float = 4.0,
          after_s: float = 8.0) -> tuple[float | None, float | None]:
    """(first sample, first fresh sample) after the link is back, s; None: none came."""
    seconds = before_s + cut_s + after_s
    with NetnsHosts(2) as hosts:
        env = hosts.env(isolated_ros_env(free_domain_id()) | {RECOVERY_ENV: recovery})
        me = [sys.executable, '-m', 'juggler_bringup.dds_recovery_probe']
        sub = subprocess.Popen(hosts.wrap(1, [*me, '--subscribe', str(seconds + 2)]), env=env,
                               stdout=subprocess.PIPE, text=True)
        pub = subprocess.Popen(hosts.wrap(0, [*me, '--publish', str(seconds + 2)]), env=env)
        time.sleep(before_s)
        if method == 'link':
            _, up = cut(hosts.run_id, 1, cut_s)
        else:   # every packet dropped, the interface left up
            _, up, _ = loss(hosts.run_id, 1, 100.0, cut_s)
        out, _ = sub.communicate(timeout=seconds + 60)
        pub.wait(timeout=60)
    samples = [tuple(map(float, line.split())) for line in out.splitlines() if line]
    after = [(stamp, arrival) for stamp, arrival in samples if arrival > up]
    first = after[0][1] - up if after else None
    fresh = next((arrival - up for stamp, arrival in after if arrival - stamp < FRESH_S), None)
    return first, fresh


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--cut', type=float, default=3.0, help='seconds (3)')
    parser.add_argument('--trials', type=int, default=3)
    parser.add_argument('--method', choices=['link', 'drop'], default='link',
                        help='link: the veth down (link_fault cut); drop: every packet dropped '
                             'by nftables, the interface up (link_fault loss 100)')
    parser.add_argument('--publish', type=float, help=argparse.SUPPRESS)
    parser.add_argument('--subscribe', type=float, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.publish:
        return _publish(args.publish)
    if args.subscribe:
        return _subscribe(args.subscribe)
    results: dict[str, list[tuple[float | None, float | None]]] = {'fast': [], 'default': []}
    for i in range(args.trials):
        for recovery in ('fast', 'default') if i % 2 == 0 else ('default', 'fast'):
            load = os.getloadavg()[0]
            first, fresh = trial(recovery, args.cut, args.method)
            results[recovery].append((first, fresh))
            print(f'trial {i + 1} {recovery:7s}: after a {args.cut:g} s cut ({args.method}), '
                  f'first sample '
                  f'{_s(first)}, first fresh (< {FRESH_S * 1e3:g} ms old) {_s(fresh)} after the '
                  f'link was back; load average {load:.1f}', flush=True)
    for recovery, rows in results.items():
        fresh = [f for _, f in rows if f is not None]
        print(f'{recovery}: first fresh sample after the link was back, median '
              f'{_s(statistics.median(fresh)) if fresh else "-"} of {len(fresh)}/{len(rows)}')
    return 0


def _s(x: float | None) -> str:
    return '-' if x is None else f'{x:.3f} s'


if __name__ == '__main__':
    sys.exit(main())
