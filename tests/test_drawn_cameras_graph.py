"""The one-ball graph in lockstep with cameras as real ones deliver: juggler_sim's drawn_camera
(bayer_rggb8, a plumb_bob lens, the right camera exposing 3 ms after the left) instead of the
MuJoCo render. The vision pairs them within pair_tolerance, undistorts the centroids, and the
observer removes the ball's motion between the two exposures: the graph juggles as with the
ideal cameras, and the observer tracks as well."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from graph_helpers import spin_until
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Image
from test_one_ball_graph import run_graph

from juggler_bringup.bag_analysis import analyze_bag
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateArray

pytestmark = pytest.mark.integration


def test_juggles_with_bayer_distorted_free_running_cameras(tmp_path: Path):
    bag = run_graph(tmp_path, 10.0, cli=('--cameras', 'drawn'))
    run = analyze_bag(bag)
    ball = run.balls[0]
    assert ball.drops == 0 and ball.strikes >= 13, (ball.drops, ball.strikes)
    heights = np.array([a.position[2] for a in ball.apexes if a.after_body == 'paddle'])[3:]
    assert np.sqrt(np.mean((heights - run.apex_set_point[2]) ** 2)) < 0.02
    [track] = [o for o in run.observer if o.truth_id == 0 and o.samples > 1000]
    assert track.in_flight_position_rms <= 0.003
    assert track.in_flight_velocity_rms <= 0.03
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/ball/measurements']
        offsets, sensitive = set(), 0
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            left = msg.left_stamp.sec * 10**9 + msg.left_stamp.nanosec
            right = msg.right_stamp.sec * 10**9 + msg.right_stamp.nanosec
            offsets.add(right - left)
            sensitive += sum(bool(np.any(m.velocity_sensitivity)) for m in msg.measurements)
    assert offsets == {3_000_000} and sensitive > 400


def test_a_resent_trigger_resends_the_frame_unchanged(start_node, rclpy_node):
    """The lockstep simulator re-sends a stalled tick's trigger (a reader that matched late lost
    its frame, and the chain waits for that frame): the camera must send the same frame again,
    not ignore the trigger (a run stalled for good so) nor draw it anew (new noise); an older
    trigger is refused."""
    start_node('juggler_sim', 'drawn_camera', 'drawn_camera', {})
    node = rclpy_node
    trigger = node.create_publisher(BallStateArray, topics.SIM_EXPOSURE_BALL_TRUTH, qos.SENSOR)
    images: list[Image] = []
    node.create_subscription(Image, f'{topics.LEFT_CAMERA_NAMESPACE}/image_raw', images.append,
                             qos.IMAGE)
    assert spin_until(node, lambda: trigger.get_subscription_count() > 0, 20)
    spin_until(node, lambda: False, 1.0)
    ball = conv.Ball(0, np.array([0.0, 0.6, 0.8]), np.array([0.2, 0.0, 1.0]))
    for stamp in (10_000_000, 10_000_000, 8_000_000, 12_000_000):
        trigger.publish(conv.ball_state_array(stamp, [ball]))
        spin_until(node, lambda: False, 0.3)
    assert spin_until(node, lambda: len(images) >= 3, 10)
    spin_until(node, lambda: False, 1.0)
    assert [to_ns(i.header.stamp) for i in images] == [10_000_000, 10_000_000, 12_000_000]
    assert bytes(images[0].data) == bytes(images[1].data)
