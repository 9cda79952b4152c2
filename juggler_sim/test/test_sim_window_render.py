"""Windowed rendering gives the very images of the full render (juggler_sim.window_render)."""

import numpy as np
import pytest

from juggler_sim.scene import BUEHGLER, WALL_ARM, SceneOptions
from juggler_sim.stereo_rig import CameraNoise, StereoRenderer
from juggler_sim.window_render import WindowedStereoRenderer

NOISE = CameraNoise(pixel_sigma=0.5)   # jitter moves the principal point: windows must follow


@pytest.mark.parametrize('robot', [BUEHGLER, WALL_ARM])
def test_windows_equal_the_full_frame(robot):
    opts = SceneOptions(robot=robot, n_balls=2)
    rng = np.random.default_rng(4)
    centre = np.asarray(robot.stereo.target, float)
    with StereoRenderer(opts, seed=2, noise=NOISE) as full, \
            WindowedStereoRenderer(opts, seed=2, noise=NOISE) as win:
        for _ in range(12):
            balls = centre + rng.uniform(-0.4, 0.4, size=(2, 3))
            if rng.random() < 0.3:
                balls[1] = np.nan                     # a parked ball is not drawn
            a, b = full.render_pair(robot.home_q, balls), win.render_pair(robot.home_q, balls)
            assert a.left.any() or a.right.any()
            np.testing.assert_array_equal(a.left, b.left)
            np.testing.assert_array_equal(a.right, b.right)
        assert win.windows_rendered > 0


def test_ball_near_the_cameras_falls_back_to_the_full_frame():
    robot = BUEHGLER
    with WindowedStereoRenderer(SceneOptions(robot=robot, n_balls=1), window=16) as win:
        win.render_pair(robot.home_q, np.asarray(robot.stereo.target, float)[None])
        assert win.full_renders == 2 and win.windows_rendered == 0
