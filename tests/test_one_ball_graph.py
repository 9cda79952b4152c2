"""The whole one-ball graph as real processes in lockstep: it juggles, and the observer tracks.

One recorded run (module fixture) serves several checks; lockstep makes the result independent
of CPU load, so the thresholds are those of the issue, loosened only where a short run has few
samples. The long runs with the issue's figures are `python -m juggler_bringup.experiments`.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from juggler_bringup.bag_analysis import analyze_bag

pytestmark = pytest.mark.integration

SIM_SECONDS = 22.0   # ~32 paddle impacts at a 0.55 m juggle


def run_graph(tmp: Path, duration: float, *params: str, cli: tuple[str, ...] = ()) -> Path:
    bag = tmp / 'bag'
    cmd = [sys.executable, '-m', 'juggler_bringup.cli', 'run', 'one_ball', '--duration',
           str(duration), '--record', str(bag), '--log-dir', str(tmp / 'logs'), *cli]
    for p in params:
        cmd += ['--param', p]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    return bag


@pytest.fixture(scope='module')
def juggle(tmp_path_factory: pytest.TempPathFactory):
    return analyze_bag(run_graph(tmp_path_factory.mktemp('one_ball'), SIM_SECONDS))


def test_juggles_thirty_impacts_within_two_cm(juggle):
    ball = juggle.balls[0]
    assert ball.drops == 0
    assert ball.strikes >= 30
    z_set = juggle.apex_set_point[2]
    heights = np.array([a.position[2] for a in ball.apexes if a.after_body == 'paddle'])[3:]
    assert heights.size >= 25
    assert np.sqrt(np.mean((heights - z_set) ** 2)) < 0.02
    xy = np.array([a.position[:2] for a in ball.apexes if a.after_body == 'paddle'])[3:]
    assert np.sqrt(np.mean(np.sum((xy - juggle.apex_set_point[:2]) ** 2, axis=1))) < 0.02


def test_observer_tracks_the_ball_in_flight_and_after_impacts(juggle):
    [track] = [o for o in juggle.observer if o.truth_id == 0 and o.samples > 1000]
    # The goals themselves (the 20 s experiment run: 1.57 mm, 1.02 cm/s, 1.7 cm/s).
    assert track.in_flight_position_rms <= 0.002
    assert track.in_flight_velocity_rms <= 0.02
    assert track.impacts_evaluated >= 25
    assert track.post_impact_velocity_rms[2] < 0.05      # within 3 frames after the impact
    assert track.post_impact_velocity_rms[4] < 0.05      # and it stays there


def test_ten_percent_dropped_frames_lose_no_track(tmp_path: Path):
    run = analyze_bag(run_graph(tmp_path, 8.0, 'stereo_camera.drop_probability=0.1'))
    tracks = [o for o in run.observer if o.samples > 100]
    assert len(tracks) == 1, [(o.track_id, o.samples) for o in run.observer]
    assert tracks[0].samples > 0.9 * 8.0 * 500   # one track from the first frames to the end
    assert run.balls[0].drops == 0 and run.balls[0].strikes >= 10
