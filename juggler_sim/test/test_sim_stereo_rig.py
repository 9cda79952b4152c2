"""(c) Camera geometry: CameraInfo P projects the true ball centre onto the rendered blob
centroid."""

import cv2
import numpy as np
import pytest

from juggler_sim.scene import BALL_RADIUS, BUEHGLER, SceneOptions
from juggler_sim.stereo_rig import (
    NO_NOISE,
    CameraNoise,
    StereoGeometry,
    StereoRenderer,
    cylinder_points,
    fits_in_view,
)

DG = 0.05
HOME = BUEHGLER.home_q
# across the juggling volume (r <= 0.66, z in [dg - 0.1, dg + 1.0]); none behind the arm
POSITIONS = np.array([
    [0.0, 0.0, 1.05], [0.62, 0.0, 1.0], [-0.6, 0.1, 1.0], [0.0, 0.62, 0.5], [0.0, -0.62, 0.0],
    [0.4, 0.4, -0.04], [-0.4, -0.45, 0.6], [0.3, -0.5, 0.9], [-0.3, 0.5, 0.25],
])


@pytest.fixture(scope='module')
def renderer():
    r = StereoRenderer(SceneOptions(n_balls=1), noise=NO_NOISE)
    yield r
    r.close()


def centroid(img, guess, half=24):
    """Threshold + moments in a window around ``guess`` (what the vision node does)."""
    u0, v0 = int(round(guess[0])), int(round(guess[1]))
    x0, y0 = max(u0 - half, 0), max(v0 - half, 0)
    win = img[y0:v0 + half + 1, x0:u0 + half + 1]
    _, binary = cv2.threshold(win, 127, 255, cv2.THRESH_BINARY)
    m = cv2.moments(binary, binaryImage=True)
    assert m['m00'] > 0, 'no blob'
    return np.array([x0 + m['m10'] / m['m00'], y0 + m['m01'] / m['m00']]), m['m00']


def test_volume_is_in_view_of_both_cameras():
    geom = StereoGeometry(BUEHGLER.stereo)
    r = 0.66 + BALL_RADIUS
    pts = cylinder_points(r, DG - 0.1 - BALL_RADIUS, DG + 1.0 + BALL_RADIUS)
    assert fits_in_view(geom, pts, margin_px=10.0)


def test_camera_info_convention():
    geom = StereoGeometry(BUEHGLER.stereo)
    cfg = BUEHGLER.stereo
    # off-axis rig: the principal points move apart so the target sits at both image centres
    shift = cfg.fx * cfg.baseline / 2 / np.linalg.norm(np.subtract(cfg.target, cfg.position))
    for cam, cx in zip(geom.cameras, (319.5 - shift, 319.5 + shift)):
        assert np.allclose(cam.K, [[cfg.fx, 0, cx], [0, cfg.fx, 239.5], [0, 0, 1]], atol=1e-12)
        assert geom.project(np.array([cfg.target]), 'left' if cam is geom.left else 'right') \
            == pytest.approx(np.array([[319.5, 239.5]]))
        assert np.array_equal(cam.R_world_optical, geom.left.R_world_optical)  # rectified
        info = cam.camera_info()
        assert info['width'] == 640 and info['height'] == 480 and len(info['p']) == 12
    assert geom.left.P[0, 3] == 0.0
    assert geom.right.P[0, 3] == pytest.approx(-cfg.fx * cfg.baseline)
    # the right camera sits +baseline along the left optical x axis
    offset = geom.to_left_optical(geom.right.position[None])[0]
    assert np.allclose(offset, [cfg.baseline, 0, 0], atol=1e-12)
    # optical frame: z forward (towards the target), y down
    R = geom.left.R_world_optical
    assert R[2, 1] < 0 and np.linalg.det(R) == pytest.approx(1.0)


def test_projection_lands_on_blob_centroid(renderer):
    geom = renderer.geometry
    worst = 0.0
    for p in POSITIONS:
        frame = renderer.render_pair(HOME, p[None], noise=False)
        for cam, img in (('left', frame.left), ('right', frame.right)):
            uv = geom.project(p[None], cam)[0]
            c, area = centroid(img, uv)
            x = geom.to_left_optical(p[None])[0]
            depth = x[2]
            # a sphere seen at angle theta off the optical axis images 1/cos(theta) larger
            # (for a given depth): ray direction from the camera's own centre
            if cam == 'right':
                x = x - [geom.config.baseline, 0.0, 0.0]
            cos_theta = depth / np.linalg.norm(x)
            expected_area = np.pi * (geom.config.fx * BALL_RADIUS / depth) ** 2 / cos_theta
            assert area == pytest.approx(expected_area, rel=0.25), 'blob partly hidden?'
            worst = max(worst, float(np.linalg.norm(c - uv)))
    print(f'worst projection-centroid distance: {worst:.3f} px')
    assert worst < 0.5


def test_white_balls_on_black(renderer):
    frame = renderer.render_pair(HOME, np.full((1, 3), np.nan), noise=False)
    assert frame.left.max() == 0 and frame.right.max() == 0  # arm, paddle, floor: black
    frame = renderer.render_pair(HOME, POSITIONS[:1], noise=False)
    assert frame.left.dtype == np.uint8 and frame.left.shape == (480, 640)
    assert set(np.unique(frame.left)) == {0, 255}  # no shading, no MSAA edges


def test_pixel_jitter_scatters_centroid_by_sigma():
    noise = CameraNoise(pixel_sigma=0.5)
    with StereoRenderer(SceneOptions(n_balls=1), seed=3, noise=noise) as r:
        p = POSITIONS[:1]
        uv = r.geometry.project(p, 'left')[0]
        errs = np.array([centroid(r.render_pair(HOME, p).left, uv)[0] - uv for _ in range(150)])
    sd = errs.std(axis=0)
    assert np.all(np.abs(sd - 0.5) < 0.12), sd
    assert np.all(np.abs(errs.mean(axis=0)) < 0.15)


def test_frame_drops_and_seeded_noise():
    noise = CameraNoise(pixel_sigma=0.5, drop_probability=0.3)
    runs = []
    for _ in range(2):
        with StereoRenderer(SceneOptions(n_balls=1), seed=7, noise=noise) as r:
            frames = [r.render_pair(HOME, POSITIONS[:1]) for _ in range(40)]
        runs.append(frames)
    dropped = [f.dropped for f in runs[0]]
    assert 4 <= sum(dropped) <= 22
    assert all(f.left is None for f in runs[0] if f.dropped)
    assert dropped == [f.dropped for f in runs[1]]
    for a, b in zip(*runs):
        assert np.array_equal(a.jitter, b.jitter)
        if not a.dropped:
            assert np.array_equal(a.left, b.left)


def test_planes_left_out_of_the_render_change_no_pixel():
    """The floor and the wall (black planes behind every ball the cameras see) are not drawn,
    for speed: the images of balls across the wall-juggling volume are the same as with them."""
    from juggler_sim.scene import WALL_ARM
    from juggler_sim.stereo_rig import _HIDDEN_GROUP
    r = StereoRenderer(SceneOptions(robot='wall_arm', n_balls=1), noise=NO_NOISE)
    try:
        rng = np.random.default_rng(0)
        pos = np.column_stack([rng.uniform(0.45, 0.86, 8), rng.uniform(-0.45, -0.05, 8),
                               rng.uniform(0.3, 1.2, 8)])
        q = np.array(WALL_ARM.home_q)
        hidden = [r.render_pair(q, p[None]) for p in pos]
        r._vopt.geomgroup[_HIDDEN_GROUP] = 1
        shown = [r.render_pair(q, p[None]) for p in pos]
    finally:
        r.close()
    for a, b in zip(hidden, shown):
        assert (a.left > 128).sum() > 50                   # the ball is in view
        np.testing.assert_array_equal(a.left, b.left)
        np.testing.assert_array_equal(a.right, b.right)


def test_quaternion_of_the_geometry_equals_mujocos() -> None:
    """stereo_geometry's numpy quaternion (no MuJoCo there) against mju_mat2Quat."""
    from juggler_sim.stereo_geometry import rotation_to_quaternion_xyzw
    from juggler_sim.stereo_rig import _mat_to_quat_wxyz
    rng = np.random.default_rng(0)
    for _ in range(200):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        q *= np.sign(np.linalg.det(q))
        w, x, y, z = _mat_to_quat_wxyz(q)
        expected = np.array([x, y, z, w]) * (1.0 if w >= 0.0 else -1.0)
        np.testing.assert_allclose(rotation_to_quaternion_xyzw(q), expected, atol=1e-12)
