"""The wall scenario as real processes in lockstep (simulator, stereo cameras at 120 Hz, stereo
processor, observer, wall law, task-space torque controller): >= 20 consecutive wall hits, scored from
the simulator's ground truth /sim/impacts in the recorded bag."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from juggler_bringup.bag_analysis import analyze_bag
from juggler_control.wall_metrics import consecutive_wall_hits, hit_point_errors, wall_hit_flags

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
    assert 'floor' not in bodies and 'arm' not in bodies, bodies
    assert consecutive_wall_hits(bodies) >= 20, bodies
    hits = [ball.impacts[k].position[:2] for k, wall in wall_hit_flags(bodies) if wall][3:]
    mean, rms = hit_point_errors(np.array(hits), [0.65, -0.25])     # racket contact points
    assert np.all(np.abs(mean) < 0.03) and np.all(rms < 0.03), (mean, rms)
