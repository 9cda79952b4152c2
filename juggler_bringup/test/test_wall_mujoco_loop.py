"""Wall juggling closed in MuJoCo without ROS (wall_mujoco_loop): the wall arm, the wall law with
its reference shaping, the task-space controller, stereo pixel noise into the observer core. A short
run: paddle phase, then wall hits near (x_bd, y_bd) with the apex held, scored by
juggler_bringup.scoring (whose definitions test_scoring pins)."""

import numpy as np
import pytest


def test_short_run_juggles_against_the_wall():
    from juggler_bringup.harness.wall_mujoco_loop import LoopConfig, run
    result = run(None, LoopConfig(duration=5.2, seed=3))
    assert not result.dropped() and result.ik_failures == 0
    assert result.consecutive_wall_hits() >= 6
    first = result.racket_hits()[0][0]
    assert first.time == pytest.approx(
        np.sqrt(2 * 0.35 / 9.81), abs=0.01
    )  # released 0.35 m above p_h
    mean, rms = result.hit_point_errors(skip=2)
    assert np.all(np.abs(mean) < 0.02) and np.all(rms < 0.02)
    assert np.all(np.abs(result.apexes(skip=2) - 0.80) < 0.02)                 # the height loop
