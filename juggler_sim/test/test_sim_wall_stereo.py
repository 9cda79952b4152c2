"""The wall arm's default 120 Hz stereo rig sees the whole wall-juggling volume: the racket
workspace around (x_bd, y_bd), the flights up to the wall and the apexes; the ball is a full,
unoccluded blob
where CameraInfo P projects it (at the racket, at the wall, at the apex)."""

import itertools

import numpy as np
import pytest

from juggler_sim.scene import BALL_RADIUS, WALL_ARM, SceneOptions
from juggler_sim.stereo_rig import NO_NOISE, StereoGeometry, StereoRenderer, fits_in_view

#: ball centres: x from the racket's reach to the wall, y around y_bd, z from the racket to the apex
VOLUME = np.array(list(itertools.product([0.40, 0.9 - BALL_RADIUS], [-0.50, 0.0], [0.20, 1.25])))
#: on the racket at home, over it, at the wall, at an apex
POSITIONS = np.array(
    [
        [0.65, -0.25, 0.352],
        [0.65, -0.25, 0.8],
        [0.878, -0.25, 0.6],
        [0.76, -0.3, 1.0],
        [0.5, -0.1, 0.45],
    ]
)


def test_volume_is_in_view_of_both_cameras():
    geom = StereoGeometry(WALL_ARM.stereo)
    assert fits_in_view(geom, VOLUME, margin_px=20.0)
    for cam in geom.cameras:                       # both optical centres in front of the wall plane
        assert cam.position[0] < 0.9


def test_ball_is_a_full_blob_at_its_projection():
    with StereoRenderer(SceneOptions(robot='wall_arm', n_balls=1), noise=NO_NOISE) as r:
        geom, home = r.geometry, WALL_ARM.home_q
        empty = r.render_pair(home, np.full((1, 3), np.nan), noise=False)
        assert empty.left.max() == 0 and empty.right.max() == 0  # arm, racket, wall, floor black
        for p in POSITIONS:
            frame = r.render_pair(home, p[None], noise=False)
            for cam, img in (('left', frame.left), ('right', frame.right)):
                rows, cols = np.nonzero(img > 127)
                c = np.array([cols.mean(), rows.mean()])
                depth = geom.to_left_optical(p[None])[0, 2]
                expected = np.pi * (geom.config.fx * BALL_RADIUS / depth) ** 2
                assert len(rows) == pytest.approx(expected, rel=0.25), (
                    p,
                    cam,
                    "blob partly hidden?",
                )
                assert np.linalg.norm(c - geom.project(p[None], cam)[0]) < 0.5
