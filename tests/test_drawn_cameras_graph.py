"""The one-ball graph in lockstep with cameras as real ones deliver: juggler_sim's drawn_camera
(bayer_rggb8, a plumb_bob lens, the right camera exposing 3 ms after the left) instead of the
MuJoCo render. The vision pairs them within pair_tolerance, undistorts the centroids, and the
observer removes the ball's motion between the two exposures: the graph juggles as with the
ideal cameras, and the observer tracks as well."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from test_one_ball_graph import run_graph

from juggler_bringup.bag_analysis import analyze_bag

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
