"""Replay a run's camera topics into a fresh stereo_processor + ball_observer and compare.

    python -m juggler_bringup.replay_check BAG [--vision-delay 0.02]

The bag's images, camera_info and /clock are republished with their original timing (the
player); a new camera-processing node and observer, started as processes on their own domain,
turn them into ball states, which this process collects and compares with the ``/ball/states``
recorded in the same bag, stamp by stamp. This is how a changed observer is tested against a
recorded run; with the nodes unchanged the two agree, which shows the vision chain is a function
of its inputs (lockstep), not of timing.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
import yaml
from juggler_interfaces import qos
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateArray
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader

from juggler_bringup import launcher
from juggler_bringup.executables import executable_path
from juggler_bringup.scenario import NodeSpec

CAMERA_TOPICS = ['/clock', '/stereo/left/image_raw', '/stereo/right/image_raw',
                 '/stereo/left/camera_info', '/stereo/right/camera_info']
StateTable = dict[int, tuple[np.ndarray, np.ndarray]]   # stamp ns -> (position, velocity)


def recorded_states(bag: Path) -> StateTable:
    """The first tracked ball of every recorded /ball/states message, by stamp."""
    out: StateTable = {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/ball/states']
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            live = [b for b in msg.balls if b.status != 2]
            if live:
                b = live[0]
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                out[stamp] = (np.array([b.position.x, b.position.y, b.position.z]),
                              np.array([b.velocity.x, b.velocity.y, b.velocity.z]))
    return out


def compare(original: StateTable, replayed: StateTable) -> dict[str, float]:
    common = sorted(set(original) & set(replayed))
    if not common:
        raise RuntimeError('no ball-state stamps in common between the bag and the replay')
    dp = np.array([original[s][0] - replayed[s][0] for s in common])
    dv = np.array([original[s][1] - replayed[s][1] for s in common])
    return {'common_stamps': len(common), 'recorded': len(original), 'replayed': len(replayed),
            'position_rms_m': float(np.sqrt(np.mean(np.sum(dp ** 2, axis=1)))),
            'velocity_rms_m_s': float(np.sqrt(np.mean(np.sum(dv ** 2, axis=1)))),
            'position_max_m': float(np.max(np.linalg.norm(dp, axis=1)))}


def replay_into_fresh_vision(bag: Path, vision_delay: float) -> StateTable:
    env = launcher.isolated_ros_env(None)
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'FASTRTPS_DEFAULT_PROFILES_FILE'):
        os.environ[key] = env[key]
    fresh: StateTable = {}
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / 'params.yaml'
        params.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
            'use_sim_time': True, 'lockstep': True}},
            'ball_observer': {'ros__parameters': {'vision_delay': vision_delay}}}))
        nodes = [subprocess.Popen(launcher.node_command(NodeSpec('juggler_vision', exe, exe),
                                                        params), env=env,
                                  preexec_fn=launcher.die_with_parent,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                 for exe in ('stereo_processor', 'ball_observer')]
        context = rclpy.Context()
        rclpy.init(context=context)
        try:
            node = rclpy.create_node('replay_check', context=context)

            def on_states(msg: BallStateArray) -> None:
                live = [b for b in msg.balls if b.status != 2]
                if live:
                    b = live[0]
                    fresh[to_ns(msg.header.stamp)] = (
                        np.array([b.position.x, b.position.y, b.position.z]),
                        np.array([b.velocity.x, b.velocity.y, b.velocity.z]))

            node.create_subscription(BallStateArray, 'ball/states', on_states, qos.SENSOR)
            player = subprocess.Popen(
                [str(executable_path('juggler_bringup', 'player')), str(bag), '--topics',
                 *CAMERA_TOPICS, '--wait-for-subscribers', '20'], env=env,
                preexec_fn=launcher.die_with_parent, stdout=subprocess.PIPE, text=True)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            while player.poll() is None:
                executor.spin_once(timeout_sec=0.1)
            end = time.monotonic() + 3.0        # the last frames are still in the pipeline
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.1)
            print(player.stdout.read().strip())
        finally:
            rclpy.shutdown(context=context)
            for p in nodes:
                p.terminate()
                p.wait(timeout=10)
    return fresh


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', type=Path)
    parser.add_argument('--vision-delay', type=float, default=0.02)
    args = parser.parse_args(argv)
    original = recorded_states(args.bag)
    result = compare(original, replay_into_fresh_vision(args.bag, args.vision_delay))
    print(f'recorded ball states {result["recorded"]}, replayed {result["replayed"]}, '
          f'{result["common_stamps"]} stamps in common')
    print(f'replayed vs recorded: position RMS {result["position_rms_m"] * 1e3:.3f} mm '
          f'(max {result["position_max_m"] * 1e3:.3f} mm), velocity RMS '
          f'{result["velocity_rms_m_s"] * 100:.3f} cm/s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
