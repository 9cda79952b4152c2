"""Plays the ros2_control side for the bridge tests: forward_command_controller (effort) and
joint_state_broadcaster (use_local_topics), on a toy hardware of independent joints.

Like forward_command_controller it applies the last command it got for ever (no timeout) and
ignores a command of the wrong size; like joint_state_broadcaster it publishes every joint the
hardware has, in the hardware's order (here an extra ``gripper`` first and the arm's joints
shuffled), with position, velocity and the effort being applied. Each joint is a unit inertia:
q'' = effort. Usage: ros2_control_standin.py CONTROLLER JOINT [JOINT ...]
"""

from __future__ import annotations

import sys

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

RATE = 500.0


class Standin(Node):
    def __init__(self, controller: str, joints: list[str]) -> None:
        super().__init__('ros2_control_standin')
        self.joints = joints
        self.hardware = ['gripper'] + joints[::-1]
        self.q = {n: 0.0 for n in self.hardware}
        self.qd = dict(self.q)
        self.effort = dict(self.q)
        self.pub = self.create_publisher(JointState, '/joint_state_broadcaster/joint_states',
                                         QoSProfile(depth=10))
        self.create_subscription(Float64MultiArray, f'/{controller}/commands', self._on_cmd,
                                 QoSProfile(depth=10))
        self.create_timer(1.0 / RATE, self._step)

    def _on_cmd(self, msg: Float64MultiArray) -> None:
        if len(msg.data) != len(self.joints):
            self.get_logger().error(f'command size {len(msg.data)} != {len(self.joints)} joints')
            return
        self.effort.update(zip(self.joints, msg.data))

    def _step(self) -> None:
        for n in self.hardware:
            self.qd[n] += self.effort[n] / RATE
            self.q[n] += self.qd[n] / RATE
        msg = JointState(name=list(self.hardware), position=[self.q[n] for n in self.hardware],
                         velocity=[self.qd[n] for n in self.hardware],
                         effort=[self.effort[n] for n in self.hardware])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(msg)


def main() -> None:
    rclpy.init()
    node = Standin(sys.argv[1], sys.argv[2:])
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


if __name__ == '__main__':
    main()
