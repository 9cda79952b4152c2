"""Eqs. (2), (3), (8), (9): flight map, impact, collision map, environmental control system."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_control import impact_model as im
from juggler_description import buehgler_kinematics as bk
from juggler_interfaces.ballistics import apex_height, apex_time, fall_time


def test_apex_and_fall_times_solve_eq2() -> None:
    w = np.array([0.1, 0.4, 0.3, 0.2, -0.1, 2.5])
    s = apex_time(2.5)
    apex = im.predict_ball(w, s)
    assert apex[5] == pytest.approx(0.0, abs=1e-15)
    assert apex[2] == pytest.approx(apex_height(0.3, 2.5))
    t = fall_time(0.3, 2.5, 0.1)
    assert t > 2 * s and im.predict_ball(w, t)[2] == pytest.approx(0.1, abs=1e-14)
    assert fall_time(0.3, 2.5, 0.3) == pytest.approx(2 * s)      # back through its start height
    falling = fall_time(0.3, -1.0, 0.1)                           # already falling
    assert 0 < falling < 0.2 and im.predict_ball(w * [1, 1, 1, 1, 1, -0.4], falling)[2] == \
        pytest.approx(0.1, abs=1e-14)
    assert fall_time(0.3, 2.5, apex[2] + 0.01) is None             # never that high


def test_flight_map_matches_prediction_and_composes() -> None:
    w = np.array([0.1, 0.4, 0.3, 0.2, -0.1, 2.5])
    a, a_s = im.flight_matrices(0.3)
    np.testing.assert_allclose(a @ w + a_s, im.predict_ball(w, 0.3), atol=1e-15)
    # F^s o F^t = F^(s+t): the flow property of eq. (2).
    np.testing.assert_allclose(
        im.predict_ball(im.predict_ball(w, 0.1), 0.2), im.predict_ball(w, 0.3), atol=1e-15
    )
    np.testing.assert_allclose(im.predict_ball(im.predict_ball(w, 0.25), -0.25), w, atol=1e-15)
    # Vertical energy is a flight invariant.
    assert im.vertical_energy(im.predict_ball(w, 0.37)) == pytest.approx(
        im.vertical_energy(w), abs=1e-12
    )


def test_impact_eq3_restitution_and_tangential() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        bdot, v = rng.normal(size=3), rng.normal(size=3)
        alpha = rng.uniform(0.0, 1.0)
        after = im.impact_velocity(bdot, v, n, alpha)
        assert n @ (after - v) == pytest.approx(-alpha * (n @ (bdot - v)), abs=1e-12)
        tangential = np.eye(3) - np.outer(n, n)
        np.testing.assert_allclose(tangential @ after, tangential @ bdot, atol=1e-12)


def test_collision_map_eq8_and_environmental_system_eq9() -> None:
    q = np.array([0.2, -1.4, 0.1])
    qd = np.array([0.5, 2.0, -0.3])
    s2 = 0.4
    bdot = np.array([0.05, -0.02, -3.0])
    c = im.collision_map(bdot, q, qd, s2, alpha=0.8)
    v = bk.hit_point_jacobian(q, s2) @ qd
    np.testing.assert_allclose(
        bdot + c, im.impact_velocity(bdot, v, bk.paddle_normal(q), 0.8), atol=1e-14
    )
    b = bk.paddle_point(q, s2)
    w = np.concatenate([b, bdot])
    t = 0.5
    w_next = im.environmental_control_system(w, c, t)
    np.testing.assert_allclose(
        w_next, im.predict_ball(np.concatenate([b, bdot + c]), t), atol=1e-14
    )
