"""Wall-arm racket kinematics: FK(IK(x)) = x over the working volume, J_R and Jdot_R qd vs
differences."""

import itertools
import math

import numpy as np
import pytest

from juggler_description.wall_arm_kinematics import (
    NOMINAL_SEED,
    default_wall_arm,
    inverse_kinematics,
    normal_angles,
    normal_from_angles,
    pose_error,
    racket_frame,
    racket_jacobian,
    racket_jacobian_dot_qd,
    racket_pose,
)

NOMINAL = np.array([0.65, -0.25, 0.35, 0.0, math.radians(-15.0)])


def working_volume() -> list[np.ndarray]:
    """The hitting point +-0.15 m, theta_Rx in +-15 deg, theta_Ry in -30..0 deg (3^5 poses)."""
    offsets = [-0.15, 0.0, 0.15]
    angles_x = [math.radians(a) for a in (-15.0, 0.0, 15.0)]
    angles_y = [math.radians(a) for a in (-30.0, -15.0, 0.0)]
    return [
        NOMINAL
        + np.array([dx, dy, dz, 0.0, 0.0])
        + np.array([0, 0, 0, ax, ay + math.radians(15.0)])
        for dx, dy, dz, ax, ay in itertools.product(offsets, offsets, offsets, angles_x, angles_y)
    ]


def test_datasheet_has_the_paper_masses_and_five_active_joints():
    arm = default_wall_arm()
    masses = [j.link.mass for j in arm.chain.joints]
    assert masses[:5] == pytest.approx([6.61, 6.60, 3.80, 2.00, 1.80])
    assert masses[4] + masses[5] == pytest.approx(2.18 + 0.20)  # W56 + racket
    assert arm.names == ('joint1', 'joint2', 'joint3', 'joint5', 'joint6')
    assert arm.wall_distance == 0.9


def test_nominal_pose_racket_is_horizontal_toward_the_wall():
    r, p = racket_frame(inverse_kinematics(NOMINAL))
    assert p == pytest.approx(NOMINAL[:3], abs=1e-12)
    n = r[:, 2]
    assert n[2] == pytest.approx(math.cos(math.radians(15.0)))
    assert n[0] == pytest.approx(math.sin(math.radians(15.0)))  # tilted toward the wall at +x


def test_normal_angles_round_trip():
    for ax, ay in itertools.product(np.linspace(-1.2, 1.2, 7), repeat=2):
        assert normal_angles(normal_from_angles(ax, ay)) == pytest.approx([ax, ay], abs=1e-14)


def test_fk_of_ik_is_identity_over_the_working_volume():
    arm = default_wall_arm()
    for x in working_volume():
        q = inverse_kinematics(x, NOMINAL_SEED)
        assert np.max(np.abs(pose_error(x, racket_pose(q)))) < 1e-10
        assert np.all(q > arm.position_min) and np.all(q < arm.position_max)
        assert np.linalg.cond(racket_jacobian(q)) < 50.0  # well away from singularities


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(1)
    for x in working_volume()[::17]:
        q = inverse_kinematics(x)
        j = racket_jacobian(q)
        h = 1e-6
        jd = np.column_stack(
            [
                pose_error(racket_pose(q + h * e), racket_pose(q - h * e)) / (2 * h)
                for e in np.eye(5)
            ]
        )
        assert j == pytest.approx(jd, abs=1e-8)
        qd = rng.normal(size=5)
        # Jdot qd = d^2/dt^2 x_R(q + t qd) at t = 0
        h = 1e-4
        xdd = (
            pose_error(racket_pose(q + h * qd), racket_pose(q))
            - pose_error(racket_pose(q), racket_pose(q - h * qd))
        ) / h**2
        assert racket_jacobian_dot_qd(q, qd) == pytest.approx(xdd, abs=1e-5)
