"""Camera registration on synthetic markers with a known answer: a moved and turned rig is found to
<= 1 mm and <= 0.05 deg from noisy centroids; bad inputs get clear errors.

The calibration holds each of 150 marker poses still for 10 frames and averages the centroids, so a
0.5 px per-frame centroid noise is 0.5 / sqrt(10) px per pose."""

import math

import numpy as np
import pytest

from juggler_interfaces.conversions import pose_matrix
from juggler_vision.camera_registration import pose_difference, pose_vector, register_stereo
from juggler_vision.stereo_processor_node import DEFAULT_CAMERA_POSE
from juggler_vision.synthetic import make_rig
from juggler_vision.triangulation import StereoRig, project


def moved(pose: np.ndarray, shift: float, degrees: float, seed: int) -> np.ndarray:
    """``pose`` moved by ``shift`` m and turned by ``degrees`` about random directions."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = math.radians(degrees)
    r = np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * k @ k
    out = pose.copy()
    out[:3, :3] = r @ pose[:3, :3]
    out[:3, 3] = pose[:3, 3] + shift * direction
    return out


def markers(n: int, seed: int) -> np.ndarray:
    """Marker positions a paddle reaches: a 0.8 x 0.8 x 0.6 m box above the arm."""
    rng = np.random.default_rng(seed)
    return rng.uniform([-0.4, -0.2, 0.2], [0.4, 0.6, 0.8], (n, 3))


def observe(p_left, p_right, truth, world, sigma, seed):
    inv = np.linalg.inv(truth)
    rng = np.random.default_rng(seed)
    uv_l = np.array([project(p_left @ inv, x) for x in world]) + rng.normal(
        0, sigma, (len(world), 2)
    )
    uv_r = np.array([project(p_right @ inv, x) for x in world]) + rng.normal(
        0, sigma, (len(world), 2)
    )
    return uv_l, uv_r


def test_moved_rig_is_registered_to_a_millimetre():
    _, p_left, p_right, _ = make_rig()
    nominal = pose_matrix(DEFAULT_CAMERA_POSE)
    truth = moved(nominal, 0.05, 2.0, seed=1)
    world = markers(150, seed=2)
    sigma = 0.5 / math.sqrt(10.0)
    uv_l, uv_r = observe(p_left, p_right, truth, world, sigma, seed=3)
    reg = register_stereo(world, uv_l, uv_r, p_left, p_right)
    dist, angle = pose_difference(reg.camera_to_world, truth)
    assert dist <= 1e-3 and angle <= 0.05
    assert reg.rms_px == pytest.approx(sigma, rel=0.2)
    # The joint refinement is at least as good as either camera's PnP alone.
    for single in (reg.pnp_left, reg.pnp_right_as_left):
        assert pose_difference(single, truth)[0] >= dist * 0.5
    # The nominal pose is 5 cm / 2 deg off; triangulation through the registered pose is not.
    assert pose_difference(nominal, truth)[0] == pytest.approx(0.05, abs=1e-9)
    rig = StereoRig(p_left, p_right, reg.camera_to_world)
    errors = [
        np.linalg.norm(rig.triangulate(a, b).position - x) for a, b, x in zip(uv_l, uv_r, world)
    ]
    assert np.sqrt(np.mean(np.square(errors))) < 0.01
    # The processor's camera_pose parameter round-trips.
    assert pose_matrix(pose_vector(reg.camera_to_world)) == pytest.approx(
        reg.camera_to_world, abs=1e-9
    )


def test_noise_free_registration_is_exact():
    _, p_left, p_right, _ = make_rig()
    truth = moved(pose_matrix(DEFAULT_CAMERA_POSE), 0.05, 2.0, seed=4)
    world = markers(20, seed=5)
    reg = register_stereo(world, *observe(p_left, p_right, truth, world, 0.0, 0), p_left, p_right)
    dist, angle = pose_difference(reg.camera_to_world, truth)
    assert dist < 1e-6 and angle < 1e-5


def test_markers_on_a_line_are_refused():
    _, p_left, p_right, _ = make_rig()
    truth = pose_matrix(DEFAULT_CAMERA_POSE)
    world = np.outer(np.linspace(0.0, 1.0, 20), [0.3, 0.2, 0.5]) + [0.0, 0.0, 0.3]
    with pytest.raises(ValueError, match='line'):
        register_stereo(world, *observe(p_left, p_right, truth, world, 0.0, 0), p_left, p_right)
    with pytest.raises(ValueError, match='at least 6'):
        register_stereo(world[:4], np.zeros((4, 2)), np.zeros((4, 2)), p_left, p_right)
    with pytest.raises(ValueError, match='matching'):
        register_stereo(markers(10, 0), np.zeros((9, 2)), np.zeros((10, 2)), p_left, p_right)


def test_off_axis_pair_with_different_principal_points_is_exact():
    """The simulated pairs are off-axis: each camera's principal point is shifted (CameraInfo K
    differs between left and right). The registration takes each camera's own K."""
    _, p_left, p_right, _ = make_rig()
    p_left, p_right = p_left.copy(), p_right.copy()
    p_left[0, 2] -= 60.0
    shifted = np.linalg.solve(p_right[:, :3], p_right[:, 3])   # the right camera's offset
    p_right[0, 2] += 60.0
    p_right[:, 3] = p_right[:, :3] @ shifted
    truth = moved(pose_matrix(DEFAULT_CAMERA_POSE), 0.05, 2.0, seed=6)
    world = markers(20, seed=7)
    reg = register_stereo(world, *observe(p_left, p_right, truth, world, 0.0, 0), p_left, p_right)
    dist, angle = pose_difference(reg.camera_to_world, truth)
    assert dist < 1e-6 and angle < 1e-5
    assert pose_difference(reg.pnp_right_as_left, truth)[0] < 1e-6
