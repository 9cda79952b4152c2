"""Triangulation: exact on noise-free projections, covariance consistent with Monte Carlo."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_vision.synthetic import make_rig
from juggler_vision.triangulation import (
    StereoRig,
    dlt_floats,
    triangulate_dlt,
    validate_projection,
)


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [k for k in range(3) if k != axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def test_exact_on_noise_free_projections_rectified():
    rig = make_rig()[0]
    rng = np.random.default_rng(0)
    for x in rng.uniform([-0.5, -0.3, 0.2], [0.5, 0.5, 1.2], (50, 3)):
        sp = rig.triangulate(*rig.project(x))
        np.testing.assert_allclose(sp.position, x, atol=1e-9)
        assert sp.reprojection_error < 1e-6


def test_exact_for_general_projections():
    """Verged, non-rectified cameras (different intrinsics): the DLT still recovers the point."""
    k1 = np.array([[600.0, 0, 320], [0, 610.0, 240], [0, 0, 1]])
    k2 = np.array([[650.0, 0.5, 300], [0, 640.0, 250], [0, 0, 1]])
    r2 = _rot(1, -0.3) @ _rot(0, 0.05)
    p1 = np.hstack([k1, np.zeros((3, 1))])
    p2 = k2 @ np.hstack([r2, np.array([[-0.5], [0.02], [0.1]])])
    rig = StereoRig(p1, p2)
    assert not rig.rectified
    for x in np.random.default_rng(1).uniform([-0.3, -0.3, 1.5], [0.3, 0.3, 2.5], (30, 3)):
        np.testing.assert_allclose(triangulate_dlt(p1, p2, *rig.project(x)), x, atol=1e-9)
        np.testing.assert_allclose(rig.triangulate(*rig.project(x)).position, x, atol=1e-9)


def test_covariance_matches_monte_carlo():
    rig = make_rig()[0]
    rng = np.random.default_rng(2)
    x = np.array([0.2, 0.1, 0.9])
    uvl, uvr = rig.project(x)
    sigma = 0.5
    pts = np.array(
        [
            rig.triangulate(uvl + rng.normal(0, sigma, 2), uvr + rng.normal(0, sigma, 2)).position
            for _ in range(4000)
        ]
    )
    mc = np.cov(pts.T)
    cov = rig.triangulate(uvl, uvr, sigma).covariance
    np.testing.assert_allclose(np.sqrt(np.diag(mc)), np.sqrt(np.diag(cov)), rtol=0.06)
    np.testing.assert_allclose(
        mc, cov, atol=0.06 * np.sqrt(np.outer(np.diag(cov), np.diag(cov))).max()
    )
    # Depth (world y) is the noisy axis: Z^2 sigma_d / (f B) with sigma_d = sqrt(2) sigma.
    assert np.sqrt(cov[1, 1]) == pytest.approx(2.1**2 * np.sqrt(2) * sigma / (600 * 0.4), rel=0.1)


def test_rig_pose_and_disparity():
    rig, p_left, p_right, pose = make_rig()
    cam = StereoRig(p_left, p_right)  # camera frame, no pose
    x_world = np.array([0.1, 0.2, 0.7])
    x_cam = np.linalg.inv(pose) @ np.append(x_world, 1.0)
    np.testing.assert_allclose(
        cam.triangulate(*rig.project(x_world)).position, x_cam[:3], atol=1e-9
    )
    uvl, uvr = rig.project(x_world)
    assert uvl[1] == pytest.approx(uvr[1])
    d_min, d_max = rig.disparity_range(1.0, 3.0)
    assert d_min == pytest.approx(600 * 0.4 / 3.0) and d_min < uvl[0] - uvr[0] < d_max


@pytest.mark.parametrize(
    'p, match',
    [
        (np.zeros((3, 3)), '3x4'),
        (np.full((3, 4), np.nan), 'finite'),
        (np.zeros((3, 4)), 'not calibrated'),
        (np.zeros(11), '3x4'),
    ],
)
def test_invalid_projection_rejected(p, match):
    with pytest.raises(ValueError, match=match):
        validate_projection(p, 'P_left')
    with pytest.raises(ValueError, match='P_left'):
        StereoRig(p, make_rig()[2])


def test_flat_camera_info_p_accepted_and_bad_pose_rejected():
    _, p_left, p_right, _ = make_rig()
    StereoRig(p_left.ravel().tolist(), p_right.ravel())
    with pytest.raises(ValueError, match='rigid'):
        StereoRig(p_left, p_right, 2.0 * np.eye(4))


def test_zero_disparity_raises():
    _, p_left, _, _ = make_rig()
    with pytest.raises(ValueError, match='parallel'):
        triangulate_dlt(p_left, p_left, (300.0, 200.0), (300.0, 200.0))


def _verged_rig() -> StereoRig:
    k1 = np.array([[600.0, 0, 320], [0, 610.0, 240], [0, 0, 1]])
    k2 = np.array([[650.0, 0.5, 300], [0, 640.0, 250], [0, 0, 1]])
    p2 = k2 @ np.hstack([_rot(1, -0.3) @ _rot(0, 0.05), np.array([[-0.5], [0.02], [0.1]])])
    return StereoRig(np.hstack([k1, np.zeros((3, 1))]), p2)


@pytest.mark.parametrize('rig, lo, hi', [
    (make_rig()[0], [-0.5, -0.3, 0.2], [0.5, 0.5, 1.2]),
    (_verged_rig(), [-0.3, -0.3, 1.5], [0.3, 0.3, 2.5]),
])
def test_float_path_is_the_numpy_formulation(rig, lo, hi):
    """The float path (power iteration on adj(A) adj(A)^T, floats) gives the SVD path's point,
    covariance and reprojection error to rounding, noise-free to 3 px of centroid noise."""
    rng = np.random.default_rng(3)
    for x in rng.uniform(lo, hi, (300, 3)):
        uvl, uvr = rig.project(x)
        for sigma in (0.0, 0.1, 0.5, 3.0):
            a, b = uvl + rng.normal(0, sigma, 2), uvr + rng.normal(0, sigma, 2)
            ref = rig.triangulate(a, b, 0.5, float_path=False)
            got = rig.triangulate(a, b, 0.5)
            np.testing.assert_allclose(got.position, ref.position, rtol=0, atol=1e-12)
            np.testing.assert_allclose(got.covariance, ref.covariance, rtol=1e-10,
                                       atol=1e-10 * np.abs(ref.covariance).max())
            assert got.reprojection_error == pytest.approx(ref.reprojection_error, abs=1e-10)
            ref_dlt = triangulate_dlt(rig.p_left, rig.p_right, a, b)
            fl = dlt_floats(rig.p_left_rows, rig.p_right_rows, a, b)
            np.testing.assert_allclose(fl, ref_dlt, rtol=0, atol=1e-12)


def test_float_path_hands_parallel_rays_to_the_svd():
    """Zero disparity: the float DLT does not decide, the SVD raises as before."""
    _, p_left, _, _ = make_rig()
    rig = StereoRig(p_left, p_left)
    assert dlt_floats(rig.p_left_rows, rig.p_right_rows, (300.0, 200.0), (300.0, 200.0)) is None
    with pytest.raises(ValueError, match='parallel'):
        rig.triangulate((300.0, 200.0), (300.0, 200.0))


def test_velocity_sensitivity_float_path_is_the_numpy_formulation():
    rig = _verged_rig()
    rng = np.random.default_rng(4)
    for x in rng.uniform([-0.3, -0.3, 1.5], [0.3, 0.3, 2.5], (100, 3)):
        dt_left, dt_right = rng.uniform(-0.01, 0.01, 2)
        ref = rig.velocity_sensitivity(x, dt_left, dt_right, float_path=False)
        got = rig.velocity_sensitivity(x, dt_left, dt_right)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
