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


@pytest.mark.parametrize('robot', [BUEHGLER, WALL_ARM])
def test_culled_windows_keep_the_arm_that_hides_a_ball(robot):
    """Each window is drawn with only the geoms that reach into its frustum: a ball just behind
    the striker, partly hidden from the left camera, comes out as in the full render, and the
    geoms far from the window were left out."""
    opts = SceneOptions(robot=robot, n_balls=1)
    with StereoRenderer(opts, seed=2, noise=NOISE) as full, \
            WindowedStereoRenderer(opts, seed=2, noise=NOISE) as win:
        full.set_state(robot.home_q, None)
        striker = full.data.geom_xpos[full.model.geom(robot.striker_geom).id].copy()
        ray = striker - win.geometry.cameras[0].position
        seen = []                                   # ball pixels in the left image
        for behind in (-0.1, 0.0, 0.03, 0.06):      # in front of the striker, then behind it
            ball = striker + behind * ray / np.linalg.norm(ray)
            a, b = full.render_pair(robot.home_q, ball[None]), win.render_pair(robot.home_q,
                                                                               ball[None])
            np.testing.assert_array_equal(a.left, b.left)
            np.testing.assert_array_equal(a.right, b.right)
            seen.append(np.count_nonzero(a.left))
        assert seen[0] > 0 and min(seen[1:]) < 0.8 * seen[0], f'the striker hides no ball: {seen}'
        assert 0 < win.geoms_culled < win.windows_rendered * len(win._drawn)
