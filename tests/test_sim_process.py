"""The simulator and the simulated cameras as real processes, driven by a test client over DDS."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateArray, JointTorqueCommand
from sensor_msgs.msg import CameraInfo, Image, JointState

from graph_helpers import spin_until

pytestmark = pytest.mark.integration

TICKS = 250            # 0.5 s at 500 Hz
BAD_TICK = 100         # the client sends a NaN torque for this tick


def test_lockstep_exchange_with_cameras(start_node, rclpy_node):
    start_node('juggler_sim', 'sim', 'juggler_sim', {
        'startup_delay': 0.5, 'wait_for_subscribers': ['joint_states:2', 'sim/ball_truth:1']})
    start_node('juggler_sim', 'stereo_camera', 'stereo_camera', {'pixel_sigma': 0.0})
    node = rclpy_node
    cmd_pub = node.create_publisher(JointTorqueCommand, 'joint_torque_cmd', qos.COMMAND)
    states: list[int] = []
    truth: list[int] = []
    images: dict[str, list[Image]] = {'left': [], 'right': []}
    infos: dict[str, list[int]] = {'left': [], 'right': []}
    rejected: dict[str, str] = {}

    def on_state(msg: JointState) -> None:
        stamp = to_ns(msg.header.stamp)
        states.append(stamp)
        effort = [0.0, math.nan, 0.0] if len(states) == BAD_TICK else [0.0, 0.0, 0.0]
        if len(states) <= TICKS:
            cmd_pub.publish(conv.torque_command(stamp, msg.name, effort))

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith('juggler_sim'):
                rejected.update({v.key: v.value for v in status.values})

    node.create_subscription(JointState, 'joint_states', on_state, qos.SENSOR)
    node.create_subscription(BallStateArray, 'sim/ball_truth',
                             lambda m: truth.append(to_ns(m.header.stamp)), qos.SENSOR)
    for side in ('left', 'right'):
        node.create_subscription(Image, f'stereo/{side}/image_raw',
                                 lambda m, s=side: images[s].append(m), qos.SENSOR)
        node.create_subscription(CameraInfo, f'stereo/{side}/camera_info',
                                 lambda m, s=side: infos[s].append(to_ns(m.header.stamp)),
                                 qos.SENSOR)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, qos.EVENTS)

    assert spin_until(node, lambda: len(states) > TICKS and len(images['right']) >= 30
                      and 'rejected/bad_command' in rejected, timeout=60.0), \
        f'{len(states)} joint states, {len(images["right"])} images, diagnostics {rejected}'

    # Lockstep: one state per tick, 2 ms apart, none skipped (the NaN tick advanced too).
    assert np.all(np.diff(states[:TICKS + 1]) == 2_000_000)
    assert truth[:TICKS] == states[:TICKS]
    assert rejected['rejected/bad_command'] == '1'
    # 60 Hz frames: first state at or after n/60 s, image and camera_info share the stamp.
    expected = [next(s for s in states if s >= round(n / 60 * 1e9)) for n in range(30)]
    for side in ('left', 'right'):
        assert [to_ns(m.header.stamp) for m in images[side][:30]] == expected
        assert infos[side][:30] == expected
        first = images[side][0]
        assert (first.encoding, first.width, first.height) == ('mono8', 640, 480)
        pixels = np.frombuffer(first.data, np.uint8).reshape(480, 640)
        assert pixels.max() == 255 and (pixels > 128).sum() > 20   # the ball is in view


def test_real_time_stale_command_gives_zero_torque(start_node, rclpy_node):
    """Real time: the newest command is applied until it is command_timeout old, then zero."""
    start_node('juggler_sim', 'sim', 'juggler_sim', {'lockstep': False, 'command_timeout': 0.02})
    node = rclpy_node
    cmd_pub = node.create_publisher(JointTorqueCommand, 'joint_torque_cmd', qos.COMMAND)
    efforts: list[tuple[int, float]] = []
    sent: list[int] = []

    def on_state(msg: JointState) -> None:
        stamp = to_ns(msg.header.stamp)
        efforts.append((stamp, msg.effort[0]))
        if not sent and stamp > 100_000_000:       # one command, then silence
            sent.append(stamp)
            cmd_pub.publish(conv.torque_command(stamp, msg.name, [5.0, 0.0, 0.0]))

    node.create_subscription(JointState, 'joint_states', on_state, qos.SENSOR)
    assert spin_until(node, lambda: bool(sent) and efforts[-1][0] > sent[0] + 300_000_000, 30)
    applied = [(t, e) for t, e in efforts if t > sent[0]]
    assert any(e == pytest.approx(5.0) for _, e in applied), 'the command was never applied'
    late = [e for t, e in applied if t > sent[0] + 40_000_000]
    assert late and all(e == 0.0 for e in late), 'a stale command kept its torque'
