"""Test helper process: publishes a graph-like load, then prints the counts it sent (JSON).

Two 640x480 mono8 image streams at 60 Hz (with camera_info), and the 500 Hz streams of the
control loop (joint states, ball truth, ball states, torque commands, /clock). Usage::

    python load_publisher.py SECONDS [--wait-subscribers N]

Waits until every publisher has N matched subscriptions before sending the first message.
Every message carries its index in header.stamp (sim time k * 2 ms), so a bag can be checked
for loss and order; /clock advances with the stamps. Halfway through it prints
``{"halfway": k}`` (one JSON line, flushed), so a test can act while messages flow.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from builtin_interfaces.msg import Time
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from juggler_msgs.msg import BallState, BallStateArray, JointTorqueCommand

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                 reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
PERIOD = 0.002
FRAME_EVERY = 8  # 500 Hz / 8 = 62.5 Hz, close to the 60 Hz cameras


def stamp(k: int) -> Time:
    ns = k * 2_000_000
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument('seconds', type=float)
    parser.add_argument('--wait-subscribers', type=int, default=1)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('load_publisher')
    pubs = {
        '/stereo/left/image_raw': node.create_publisher(Image, '/stereo/left/image_raw', QOS),
        '/stereo/right/image_raw': node.create_publisher(Image, '/stereo/right/image_raw', QOS),
        '/stereo/left/camera_info': node.create_publisher(
            CameraInfo, '/stereo/left/camera_info', QOS),
        '/stereo/right/camera_info': node.create_publisher(
            CameraInfo, '/stereo/right/camera_info', QOS),
        '/joint_states': node.create_publisher(JointState, '/joint_states', QOS),
        '/sim/ball_truth': node.create_publisher(BallStateArray, '/sim/ball_truth', QOS),
        '/ball/states': node.create_publisher(BallStateArray, '/ball/states', QOS),
        '/joint_torque_cmd': node.create_publisher(JointTorqueCommand, '/joint_torque_cmd', QOS),
        '/clock': node.create_publisher(Clock, '/clock', QOS),
    }
    deadline = time.monotonic() + 20.0
    while any(p.get_subscription_count() < args.wait_subscribers for p in pubs.values()):
        if time.monotonic() > deadline:
            missing = [n for n, p in pubs.items() if p.get_subscription_count() < 1]
            print(json.dumps({'error': f'no subscriber matched on {missing}'}))
            return 1
        time.sleep(0.05)
    time.sleep(0.2)
    image = Image(height=480, width=640, encoding='mono8', step=640, data=bytes(640 * 480))
    info = CameraInfo(height=480, width=640)
    joints = JointState(name=['joint1', 'joint2', 'joint3'], position=[0.1, 0.2, 0.3])
    balls = BallStateArray(balls=[BallState(id=0)])
    torque = JointTorqueCommand(name=['joint1', 'joint2', 'joint3'], effort=[0.0, 0.0, 0.0])
    counts = {name: 0 for name in pubs}
    n_ticks = int(args.seconds / PERIOD)
    start = time.monotonic()
    for k in range(n_ticks):
        delay = start + k * PERIOD - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        t = stamp(k)
        out = [('/clock', Clock(clock=t))]
        for msg, name in ((joints, '/joint_states'), (balls, '/sim/ball_truth'),
                          (balls, '/ball/states'), (torque, '/joint_torque_cmd')):
            msg.header.stamp = t
            if name == '/sim/ball_truth':
                msg.balls[0].position.z = float(k)
            out.append((name, msg))
        if k % FRAME_EVERY == 0:
            image.header.stamp = info.header.stamp = t
            for side in ('left', 'right'):
                out.append((f'/stereo/{side}/camera_info', info))
                out.append((f'/stereo/{side}/image_raw', image))
        for name, msg in out:
            pubs[name].publish(serialize_message(msg))
            counts[name] += 1
        if k == n_ticks // 2:
            print(json.dumps({'halfway': k}), flush=True)   # an event a test can wait on
    elapsed = time.monotonic() - start
    time.sleep(0.5)  # let reliable retransmissions finish before the writers go away
    print(json.dumps({'counts': counts, 'elapsed': elapsed}))
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
