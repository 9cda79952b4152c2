"""The ros2_control bridge as a real process between the graph's topics and a process that plays
ros2_control (tests/ros2_control_standin.py: forward_command_controller + joint_state_broadcaster).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from graph_helpers import spin_until
from sensor_msgs.msg import JointState

from juggler_interfaces import qos
from juggler_interfaces.stamps import from_ns
from juggler_msgs.msg import JointTorqueCommand

pytestmark = pytest.mark.integration

JOINTS = ['joint1', 'joint2', 'joint3']
TIMEOUT = 0.05


@pytest.fixture
def standin(ros_domain, tmp_path):
    log = open(tmp_path / 'standin.log', 'wb')
    proc = subprocess.Popen(
        [
            sys.executable,
            str(Path(__file__).with_name("ros2_control_standin.py")),
            "effort_controller",
            *JOINTS,
        ],
        env=ros_domain,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    yield proc
    proc.terminate()
    proc.wait(timeout=10)


def test_bridge_orders_commands_times_out_and_refuses_bad_ones(start_node, standin, rclpy_node):
    start_node('juggler_control', 'ros2_control_bridge', 'ros2_control_bridge',
               {'robot': 'buehgler', 'command_timeout': TIMEOUT, 'watchdog_rate': 200.0})
    node = rclpy_node
    cmd_pub = node.create_publisher(JointTorqueCommand, 'joint_torque_cmd', qos.COMMAND)
    states: list[tuple[float, JointState]] = []
    node.create_subscription(JointState, 'joint_states',
                             lambda m: states.append((time.monotonic(), m)), qos.SENSOR)
    diag: dict[str, str] = {}

    def on_diag(msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.name.endswith('ros2_control_bridge'):
                diag.update({v.key: v.value for v in s.values})
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, qos.EVENTS)
    # the bridge republishes the broadcaster's states: robot joints only, datasheet order
    assert spin_until(node, lambda: len(states) > 10 and cmd_pub.get_subscription_count(), 30)
    assert all(m.name == JOINTS for _, m in states)

    def command(names, effort):
        msg = JointTorqueCommand(name=names, effort=effort)
        msg.header.stamp = from_ns(node.get_clock().now().nanoseconds)
        cmd_pub.publish(msg)

    def effort_now():
        return np.array(states[-1][1].effort)

    # commands in any name order reach the controller in its joint order; keep them fresh
    deadline = time.monotonic() + 1.0
    while time.monotonic() < deadline:
        command(['joint3', 'joint1', 'joint2'], [3.0, 1.0, 2.0])
        spin_until(node, lambda: False, 0.01)
    np.testing.assert_allclose(effort_now(), [1.0, 2.0, 3.0])
    q_moving = np.array(states[-1][1].velocity)
    assert np.all(q_moving > 0.2), q_moving  # the stand-in integrated them, joint by joint

    # silence: the bridge's watchdog zeroes the effort (the controller itself never would)
    t_last = time.monotonic()
    assert spin_until(node, lambda: not np.any(effort_now()), 5.0), effort_now()
    t_zero = next(t for t, m in states if t > t_last and not np.any(m.effort))
    print(f'last command -> zero effort seen in joint_states: {(t_zero - t_last) * 1e3:.1f} ms')
    assert t_zero - t_last < TIMEOUT + 0.25

    # NaN, unknown names, wrong length: each refused, counted, zero effort at once
    for names, effort in ((JOINTS, [1.0, float('nan'), 0.0]), (['a', 'b', 'c'], [1.0] * 3),
                          (JOINTS, [1.0, 1.0])):
        command(['joint1', 'joint2', 'joint3'], [4.0, 4.0, 4.0])
        assert spin_until(node, lambda: effort_now()[0] == 4.0, 5.0)
        command(names, effort)
        assert spin_until(node, lambda: not np.any(effort_now()), 5.0), (names, effort)
    assert spin_until(node, lambda: int(diag.get('rejected/bad_command', 0)) == 3, 5.0), diag
    # a command stamped long ago is stale on arrival: refused too
    msg = JointTorqueCommand(name=JOINTS, effort=[5.0, 5.0, 5.0])
    msg.header.stamp = from_ns(node.get_clock().now().nanoseconds - int(1e9))
    cmd_pub.publish(msg)
    assert spin_until(node, lambda: int(diag.get('rejected/stale_command', 0)) == 1, 5.0), diag
    assert not np.any(effort_now())

    # one commander (juggler_sim's commander_gate): the first id seen ('' here) claims the arm;
    # a command with another id is refused, counted, and never reaches the controller
    command(JOINTS, [4.0, 4.0, 4.0])
    assert spin_until(node, lambda: effort_now()[0] == 4.0, 5.0)
    seen = len(states)
    intruder = JointTorqueCommand(name=JOINTS, effort=[-9.0, -9.0, -9.0])
    intruder.header.frame_id = '/intruder'
    intruder.header.stamp = from_ns(node.get_clock().now().nanoseconds)
    cmd_pub.publish(intruder)
    assert spin_until(node, lambda: int(diag.get('rejected/second_commander', 0)) == 1, 5.0), diag
    assert all(m.effort[0] != -9.0 for _, m in states[seen:])
