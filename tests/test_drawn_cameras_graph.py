"""The one-ball graph in lockstep with cameras as real ones deliver: juggler_sim's drawn_camera
(bayer_rggb8, a plumb_bob lens, the right camera exposing 4 ms after the left) instead of the
MuJoCo render. The vision pairs them within pair_tolerance, undistorts the centroids, and the
observer removes the ball's motion between the two exposures: the graph juggles as with the
ideal cameras, and the observer tracks as well."""

from __future__ import annotations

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


@pytest.fixture(scope='module')
def drawn_run(tmp_path_factory: pytest.TempPathFactory):
    bag = run_graph(tmp_path_factory.mktemp('drawn'), 10.0, cli=('--cameras', 'drawn'))
    return bag, analyze_bag(bag)


def test_juggles_with_bayer_distorted_free_running_cameras(drawn_run):
    bag, run = drawn_run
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
    # frame 0: both at the first exposure (one start trigger), then 4 ms apart
    assert offsets == {0, 4_000_000} and sensitive > 400


def test_first_frame_after_an_impact_is_fitted(drawn_run):
    # each image is the truth of its own exposure: the ball struck between the two exposures
    # is seen struck by the right camera (drawn on its pre-impact flight, this was 172 cm/s)
    _, run = drawn_run
    [track] = [o for o in run.observer if o.truth_id == 0 and o.samples > 1000]
    assert track.post_impact_velocity_rms[0] < 0.5, track.post_impact_velocity_rms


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


def test_the_right_image_is_the_truth_of_its_own_exposure_tick(start_node, rclpy_node):
    """The right camera exposes right_offset (4 ms) after the left: its image is drawn from the
    simulator's truth of that tick, not from the left exposure's state flown on (which drew a
    ball struck in between on its pre-impact flight)."""
    start_node('juggler_sim', 'drawn_camera', 'drawn_camera', {'pixel_sigma': 0.0})
    node = rclpy_node
    trigger = node.create_publisher(BallStateArray, topics.SIM_EXPOSURE_BALL_TRUTH, qos.SENSOR)
    truth = node.create_publisher(BallStateArray, topics.SIM_BALL_TRUTH, qos.SENSOR)
    images: list[Image] = []
    node.create_subscription(Image, f'{topics.RIGHT_CAMERA_NAMESPACE}/image_raw', images.append,
                             qos.IMAGE)
    assert spin_until(node, lambda: trigger.get_subscription_count() > 0
                      and truth.get_subscription_count() > 0, 20)
    spin_until(node, lambda: False, 1.0)
    falling = conv.Ball(0, np.array([0.0, 0.45, 0.3]), np.array([0.0, 0.0, -3.0]))
    struck = conv.Ball(0, np.array([0.0, 0.45, 0.36]), np.array([0.0, 0.0, 2.4]))
    trigger.publish(conv.ball_state_array(0, [falling]))          # frame 0: both at once
    assert spin_until(node, lambda: len(images) == 1, 10)
    trigger.publish(conv.ball_state_array(20_000_000, [falling]))
    spin_until(node, lambda: False, 0.3)
    assert len(images) == 1                                       # the right one waits
    truth.publish(conv.ball_state_array(22_000_000, [falling]))
    truth.publish(conv.ball_state_array(24_000_000, [struck]))
    assert spin_until(node, lambda: len(images) == 2, 10)
    assert to_ns(images[1].header.stamp) == 24_000_000
    raw = np.frombuffer(bytes(images[1].data), np.uint8).reshape(480, 640)
    rows = np.flatnonzero(raw.max(axis=1) > 100)
    from juggler_sim.drawn_camera import DrawnStereo
    from juggler_sim.robots import get_robot
    from juggler_sim.stereo_geometry import StereoGeometry
    geometry = StereoGeometry(get_robot('buehgler').stereo)
    stereo = DrawnStereo(geometry)
    [[_, v_struck]], _ = stereo.cameras[1].raw_pixels(geometry.to_left_optical(
        struck.position[None]))
    flown = falling.position + 0.004 * falling.velocity
    [[_, v_flown]], _ = stereo.cameras[1].raw_pixels(geometry.to_left_optical(flown[None]))
    centre = 0.5 * (rows.min() + rows.max())
    assert abs(centre - v_struck) < 1.5 < abs(centre - v_flown), (centre, v_struck, v_flown)
