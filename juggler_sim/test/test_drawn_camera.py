"""drawn_camera: the ball drawn where the distorting lens puts it, as an RGGB mosaic."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_sim.drawn_camera import DrawnStereo, mosaic_rggb, paint
from juggler_sim.scene import get_robot
from juggler_sim.stereo_rig import StereoGeometry


def _red_centroid(raw: np.ndarray) -> np.ndarray:
    """Centroid of the lit red sites (even rows, even columns) of an RGGB mosaic."""
    red = raw[0::2, 0::2].astype(float)
    v, u = np.nonzero(red > 128)
    return np.array([2 * u.mean(), 2 * v.mean()])


def test_mosaic_keeps_one_colour_per_site():
    rgb = np.zeros((4, 4, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 10, 20, 30
    raw = mosaic_rggb(rgb)
    assert raw[0, 0] == 10 and raw[0, 1] == 20 and raw[1, 0] == 20 and raw[1, 1] == 30


@pytest.mark.parametrize('index,name', [(0, 'left'), (1, 'right')])
def test_ball_is_drawn_at_its_distorted_projection(index, name):
    geometry = StereoGeometry(get_robot('buehgler').stereo)
    stereo = DrawnStereo(geometry, distortion=(-0.3, 0.1, 0.0, 0.0, 0.0))
    ball = np.array([[0.25, 0.3, 0.9]])  # off-centre: the lens moves it several pixels
    raw = stereo.draw(index, ball)
    assert raw.shape == (480, 640) and raw.dtype == np.uint8
    pinhole = geometry.project(ball, name)[0]
    distorted = stereo.cameras[index].raw_pixels(geometry.to_left_optical(ball))[0][0]
    centroid = _red_centroid(raw)
    assert np.linalg.norm(centroid - distorted) < 0.6  # red sites sample every other pixel
    assert np.linalg.norm(distorted - pinhole) > 3.0
    info = stereo.cameras[index].camera_info()
    assert info['d'] == [-0.3, 0.1, 0.0, 0.0, 0.0] and info['distortion_model'] == 'plumb_bob'


def test_bad_distortion_is_refused():
    with pytest.raises(ValueError, match='5 finite plumb_bob'):
        DrawnStereo(StereoGeometry(get_robot('buehgler').stereo), distortion=(0.1, 0.0))


def test_a_ball_far_out_of_view_is_not_drawn():
    """A ball flown far away (its distorted projection beyond cv2's int range, or folded back
    into the image by the lens polynomial) is not drawn, and drawing does not fail."""
    geometry = StereoGeometry(get_robot('buehgler').stereo)
    stereo = DrawnStereo(geometry)
    cam = geometry.left
    grazing = cam.position + cam.R_world_optical @ np.array([1.0, 0.0, 1e-9])  # x / z = 1e9
    for far in ([0.0, 0.45, 5e6], [-400.0, 3000.0, 0.5], [1e3, -1e3, 1e3], grazing):
        image = stereo.draw(0, np.array([far]))
        assert image.max() <= 8, far
    assert stereo.draw(0, np.array([[0.0, 0.45, 0.6]])).max() > 100   # in view: drawn


def test_the_patch_is_the_whole_frame_drawn():
    """draw paints the discs on a patch around them: the same pixels as the whole frame drawn
    and mosaicked, for 0-3 balls anywhere in and out of view, at the edges and overlapping."""
    geometry = StereoGeometry(get_robot('buehgler').stereo)
    stereo = DrawnStereo(geometry, pixel_sigma=0.5, seed=3)
    rng = np.random.default_rng(0)
    lit = 0
    for k in range(600):
        balls = rng.uniform([-1.5, -1.0, -0.5], [1.5, 2.0, 2.5], size=(int(rng.integers(0, 4)), 3))
        if k % 3 == 0 and len(balls):
            balls[0] = [0.0, 0.45, 0.6] + rng.normal(0.0, 0.05, 3)   # in view
            balls[-1] = balls[0] + rng.normal(0.0, 0.01, 3)          # overlapping it
        discs = stereo.discs(k % 2, balls)
        model = stereo.cameras[k % 2].model
        image = paint(discs, model.height, model.width)
        np.testing.assert_array_equal(image, paint(discs, model.height, model.width, False))
        lit += int(image.max() > 8)
    assert lit > 150
