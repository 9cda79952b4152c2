"""A second program that tries to drive the arm: it answers every joint state with a torque.

Run as its own process in a run's ROS domain (``ROS_DOMAIN_ID``)::

    python tests/second_commander.py SECONDS [COMMANDER_ID]

It waits for ``/clock`` to pass 0.2 s (so it never stands in for a chain node in the lockstep
start gate), then for ``SECONDS`` wall seconds answers each ``/joint_states`` at once, racing the
torque controller, with a command of the same stamp: +/- 5 N m alternating, under the id
``COMMANDER_ID`` (default ``/second_commander``). Prints the number of commands it sent.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import JointTorqueCommand


def main() -> int:
    seconds = float(sys.argv[1])
    commander_id = sys.argv[2] if len(sys.argv) > 2 else '/second_commander'
    rclpy.init()
    node = rclpy.create_node('second_commander')
    pub = node.create_publisher(JointTorqueCommand, topics.JOINT_TORQUE_CMD, qos.COMMAND)
    sim_ns = [0]
    node.create_subscription(Clock, topics.CLOCK, lambda m: sim_ns.__setitem__(0, to_ns(m.clock)),
                             qos.CLOCK)
    while rclpy.ok() and sim_ns[0] < 200_000_000:
        rclpy.spin_once(node, timeout_sec=0.1)
    sent = [0]

    def answer(msg: JointState) -> None:
        sign = 1.0 if sent[0] % 2 else -1.0
        cmd = conv.torque_command(to_ns(msg.header.stamp), msg.name, [5.0 * sign] * len(msg.name))
        cmd.header.frame_id = commander_id
        pub.publish(cmd)
        sent[0] += 1

    node.create_subscription(JointState, topics.JOINT_STATES, answer, qos.SENSOR)
    end = time.monotonic() + seconds
    while rclpy.ok() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(f'sent {sent[0]} commands as {commander_id}', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
