"""Eqs. (5)-(7): forward kinematics as printed, inverse kinematics re-derived, hit-point
Jacobian."""

from __future__ import annotations

import math

import numpy as np
import pytest

from juggler_description import buehgler_kinematics as bk
from juggler_description.serial_chain import tool_frame

GEOM = bk.default_datasheet().geometry


def eq5_printed(q: np.ndarray, s2: float, d2: float, dg: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (5) exactly as printed in the paper."""
    c1, s1, c2, s2_, c3, s3 = (math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1]),
                               math.cos(q[2]), math.sin(q[2]))
    n = np.array([c1 * c2 * c3 - s1 * s3, c2 * c3 * s1 + c1 * s3, -c3 * s2_])
    p = np.array([
        -(s1 * d2) + (c1 * c2 * c3 - s1 * s3) * dg + c1 * s2_ * s2,
        c1 * d2 + (c2 * c3 * s1 + c1 * s3) * dg + s1 * s2_ * s2,
        -(c3 * s2_ * dg) + c2 * s2,
    ])
    return n, p


def random_configurations(rng: np.random.Generator, count: int) -> np.ndarray:
    lim = bk.default_datasheet().joints
    return rng.uniform(lim.position_min, lim.position_max, size=(count, 3))


def test_datasheet_loads() -> None:
    ds = bk.load_arm_datasheet()
    assert ds.geometry.d2 == pytest.approx(0.12)
    assert ds.joints.names == ('joint1', 'joint2', 'joint3')
    assert len(ds.links) == 3 and ds.links[2].mass > 0
    assert bk.load_arm_datasheet(bk.DATASHEET_PATH) == ds


def test_forward_kinematics_is_eq5() -> None:
    rng = np.random.default_rng(1)
    for q in random_configurations(rng, 200):
        s2 = rng.uniform(GEOM.paddle_s2_min, GEOM.paddle_s2_max)
        n, p = eq5_printed(q, s2, GEOM.d2, GEOM.dg)
        np.testing.assert_allclose(bk.paddle_normal(q), n, atol=1e-14)
        np.testing.assert_allclose(bk.paddle_point(q, s2), p, atol=1e-14)
        h = bk.gripper_frame(q)
        np.testing.assert_allclose(
            h @ np.array([GEOM.dg, 0.0, s2, 1.0]), np.append(p, 1.0), atol=1e-14
        )
        np.testing.assert_allclose(h[:3, :3].T @ h[:3, :3], np.eye(3), atol=1e-14)
        assert np.linalg.det(h[:3, :3]) == pytest.approx(1.0)


def test_horizontal_paddle() -> None:
    # Q* of section 3.1: cos(q3) sin(q2) = -1 puts the paddle parallel to the floor, normal up.
    q = np.array([0.3, -math.pi / 2, 0.0])
    np.testing.assert_allclose(bk.paddle_normal(q), [0, 0, 1], atol=1e-15)
    assert bk.paddle_point(q, 0.4)[2] == pytest.approx(GEOM.dg)


def test_inverse_kinematics_inverts_eq5() -> None:
    """FK(IK(b)) == b to 1e-12 at random reachable points and random q3, and IK(FK(q)) == q."""
    rng = np.random.default_rng(2)
    for q in random_configurations(rng, 500):
        s2 = rng.uniform(GEOM.paddle_s2_min, GEOM.paddle_s2_max)
        b = bk.paddle_point(q, s2)
        q1, q2, s2_ik = bk.inverse_kinematics(b, q[2])
        np.testing.assert_allclose(bk.paddle_point(np.array([q1, q2, q[2]]), s2_ik), b, atol=1e-12)
        # Inside the joint-2 range (sin q2 < 0) the branch is unique, so IK recovers q itself.
        assert q1 == pytest.approx(q[0], abs=1e-10) or abs(abs(q1 - q[0]) - 2 * math.pi) < 1e-10
        assert q2 == pytest.approx(q[1], abs=1e-10)
        assert s2_ik == pytest.approx(s2, abs=1e-12)
    # Random world points with random q3 (not generated from FK).
    for _ in range(500):
        b = rng.uniform([-0.8, -0.8, -0.3], [0.8, 0.8, 0.9])
        q3 = rng.uniform(-1.2, 1.2)
        try:
            q1, q2, s2 = bk.inverse_kinematics(b, q3)
        except ValueError:
            continue
        np.testing.assert_allclose(bk.paddle_point(np.array([q1, q2, q3]), s2), b, atol=1e-12)


def test_inverse_kinematics_rejects_unreachable() -> None:
    with pytest.raises(ValueError):
        bk.inverse_kinematics(np.array([0.01, 0.0, 0.3]))


def test_hit_point_jacobian_eq7() -> None:
    """v = D_q p(q, s) qd: compare with central differences of eq. (5) at fixed s2."""
    rng = np.random.default_rng(3)
    h = 1e-6
    for q in random_configurations(rng, 50):
        s2 = rng.uniform(GEOM.paddle_s2_min, GEOM.paddle_s2_max)
        fd = np.column_stack(
            [
                (bk.paddle_point(q + h * e, s2) - bk.paddle_point(q - h * e, s2)) / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(bk.hit_point_jacobian(q, s2), fd, atol=1e-8)


def test_the_serial_chain_has_the_frames_of_eq5() -> None:
    """buehgler_chain's tool frame is H(q) (the chain the dynamics are computed on)."""
    chain = bk.buehgler_chain()
    rng = np.random.default_rng(7)
    for q in random_configurations(rng, 20):
        r, p = tool_frame(chain, q)
        h = bk.gripper_frame(q)
        np.testing.assert_allclose(r, h[:3, :3], atol=1e-15)
        np.testing.assert_allclose(p, h[:3, 3], atol=1e-15)
