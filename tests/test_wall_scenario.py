"""The wall scenario as real processes in lockstep (simulator, stereo cameras at 120 Hz, stereo
processor, observer, wall law, task-space torque controller): >= 20 consecutive wall hits, scored
from the simulator's ground truth /sim/impacts in the recorded bag."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from juggler_bringup.bag_analysis import analyze_bag, wall_analysis
from juggler_bringup.scoring import ARM, FLOOR

pytestmark = pytest.mark.integration

#: sim seconds: the paddle phase (~1.5 s) + 20 wall flights of ~0.61 s + margin
DURATION = 15.5


def test_wall_scenario_juggles_20_wall_hits(ros_domain, tmp_path):
    bag = tmp_path / 'bag'
    cmd = [sys.executable, '-m', 'juggler_bringup.cli', 'run', 'wall', '--duration', str(DURATION),
           '--record', str(bag), '--log-dir', str(tmp_path / 'logs'),
           '--domain-id', ros_domain['ROS_DOMAIN_ID']]
    done = subprocess.run(cmd, env=ros_domain, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    ball = analyze_bag(bag).balls[0]
    bodies = [i.body for i in ball.impacts]
    assert FLOOR not in bodies and ARM not in bodies, bodies
    wall = wall_analysis(ball.impacts, None, target=(0.65, -0.25), skip=3)
    assert wall.consecutive_wall_hits >= 20, bodies
    mean, rms = np.array(wall.hit_error_mean), np.array(wall.hit_error_rms)   # ball centres
    assert np.all(np.abs(mean) < 0.03) and np.all(rms < 0.03), (mean, rms)
