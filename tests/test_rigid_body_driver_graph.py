"""The one-ball graph in lockstep against the second driver (``juggler run --driver
rigid_body``): juggler_sim/rigid_body_driver, the arm's rigid-body dynamics from its parameter
file, eq. (3) impacts, its own free-running drawn cameras, no MuJoCo. It juggles and is scored
from its own ground truth as the simulator's runs are."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from test_one_ball_graph import run_graph

from juggler_bringup.bag_analysis import analyze_bag

pytestmark = pytest.mark.integration


def test_juggles_against_the_rigid_body_driver(tmp_path: Path):
    bag = run_graph(tmp_path, 6.0, cli=('--driver', 'rigid_body'))
    run = analyze_bag(bag)
    ball = run.balls[0]
    assert ball.drops == 0 and ball.strikes >= 8, (ball.drops, ball.strikes)
    heights = np.array([a.position[2] for a in ball.apexes if a.after_body == 'paddle'])[2:]
    assert np.sqrt(np.mean((heights - run.apex_set_point[2]) ** 2)) < 0.02
    [track] = [o for o in run.observer if o.truth_id == 0 and o.samples > 1000]
    assert track.in_flight_position_rms <= 0.004
    with AnyReader([bag]) as reader:
        topics = {c.topic for c in reader.connections}
        conns = [c for c in reader.connections if c.topic == '/ball/measurements']
        offsets = set()
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            offsets.add(msg.right_stamp.sec * 10**9 + msg.right_stamp.nanosec
                        - msg.left_stamp.sec * 10**9 - msg.left_stamp.nanosec)
    assert offsets == {0, 3_000_000}   # frame 0 together, then free-running 3 ms apart
    # no exposure trigger: the driver's cameras are its own
    assert not any(t.startswith('/sim/exposure') for t in topics), topics
