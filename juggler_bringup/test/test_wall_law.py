"""Wall law, equation by equation: (7), (12)-(17) against each other and finite differences, (15)
against an exact flight, (23)-(24), (25)-(26), the predictions (27)-(29), eq. (11), the phase
logic."""

import math
from dataclasses import replace

import numpy as np
import pytest

from juggler_bringup.harness.ideal_wall_sim import _fly, _state_at, steady_incoming_velocity
from juggler_control.impact_model import predict_ball
from juggler_control.wall_law import (
    PAPER,
    WallLaw,
    WallLawParams,
    closed_loop_multiplier,
    equilibrium_product,
    gain_kx,
    hit_point_transition,
    outgoing_jacobian,
    outgoing_velocity,
    predict_hit,
    product_gradient,
    racket_matrices,
    racket_position_reference,
    racket_rebound,
    theta_rx_law,
    wall_hit_angles,
    wall_phase_ready,
    x_bd_range,
    y_transition,
)
from juggler_description.wall_arm_kinematics import normal_from_angles

P = WallLawParams()
V_IN = np.array([-0.8, -2.9])          # (v_bx, v_bz) just before a hit
THETAS = [math.radians(a) for a in (-30.0, -15.0, -5.0, 10.0)]


def test_eq12_is_eq7_in_the_xz_plane_and_eq14_is_eq12_with_eq13():
    for theta in THETAS:
        for k_h in (0.0, 0.2, 0.5):
            n = normal_from_angles(0.0, theta)
            v_racket = np.array([0.0, 0.0, -k_h * V_IN[1]])        # eq. (13)
            v3 = racket_rebound(np.array([V_IN[0], 0.0, V_IN[1]]), v_racket, n, P.e)
            a, b = racket_matrices(theta, P.e)
            v12 = a @ V_IN + b @ v_racket[[0, 2]]
            assert v3[[0, 2]] == pytest.approx(v12, abs=1e-14)
            assert outgoing_velocity(V_IN, theta, k_h, P.e) == pytest.approx(v12, abs=1e-14)


def test_B_of_eq17_and_the_vz_row_match_finite_differences():
    h = 1e-6
    for theta in THETAS:
        for k_h in (0.1, 0.2, 0.6):
            def prod(t: float, k: float) -> float:
                return float(np.prod(outgoing_velocity(V_IN, t, k, P.e)))

            fd = [
                (prod(theta + h, k_h) - prod(theta - h, k_h)) / (2 * h),
                (prod(theta, k_h + h) - prod(theta, k_h - h)) / (2 * h),
            ]
            assert product_gradient(V_IN, theta, k_h, P.e) == pytest.approx(fd, rel=1e-8)
            jac_fd = np.column_stack(
                [
                    (
                        outgoing_velocity(V_IN, theta + h, k_h, P.e)
                        - outgoing_velocity(V_IN, theta - h, k_h, P.e)
                    )
                    / (2 * h),
                    (
                        outgoing_velocity(V_IN, theta, k_h + h, P.e)
                        - outgoing_velocity(V_IN, theta, k_h - h, P.e)
                    )
                    / (2 * h),
                ]
            )
            assert outgoing_jacobian(V_IN, theta, k_h, P.e) == pytest.approx(
                jac_fd, rel=1e-7, abs=1e-8
            )


def test_eq15_matches_an_exact_flight_via_the_wall():
    for x0, vx, vz in [(0.65, 0.9, 3.0), (0.55, 1.4, 2.5), (0.75, 0.4, 3.5)]:
        w = np.array([x0, 0.0, P.p_h, vx, 0.0, vz])
        t_fall, t_wall = _fly(w, P)
        assert t_wall is not None
        assert _state_at(w, t_fall, t_wall, P)[0] == pytest.approx(
            hit_point_transition(x0, [vx, vz], P), abs=1e-13
        )


def test_eq23_gain_gives_multiplier_and_eq24_is_where_it_is_below_one():
    b1 = product_gradient(V_IN, P.theta_ry_bar, P.k_h, P.e)[0]
    a = -P.e_w + 2 * P.e_w * b1 * gain_kx(b1, P) / P.gravity          # eq. (20)'s multiplier
    assert a == pytest.approx(closed_loop_multiplier(P))
    lo, hi = x_bd_range(P)
    assert (lo, hi) == pytest.approx((1.91 * 0.9 / 2.91, 1.91 * 0.9 / 0.91))
    for x_bd in np.linspace(0.3, 2.5, 45):
        inside = abs(closed_loop_multiplier(replace(P, x_bd=x_bd))) < 1.0
        assert inside == (lo < x_bd < hi)


def test_equilibrium_orientation_sends_x_bd_to_itself():
    v = steady_incoming_velocity(P)[[0, 2]]
    for params in (P, PAPER):
        theta, k_h = wall_hit_angles(P.x_bd, v, params)
        assert float(np.prod(outgoing_velocity(v, theta, k_h, P.e))) == pytest.approx(
            equilibrium_product(P), rel=1e-10
        )
        assert math.radians(-35.0) < theta < 0.0  # tilted toward the wall, near the paper's -15 deg
    theta, k_h = wall_hit_angles(P.x_bd, v, P)
    assert outgoing_velocity(v, theta, k_h, P.e)[1] == pytest.approx(
        math.sqrt(2 * P.gravity * (P.apex_height - P.p_h))
    )


def test_eq25_matches_the_exact_rebound_and_eq26_stabilises_it():
    v0, h = 2.9, 1e-6
    a, b = y_transition(v0, P)

    def y_map(theta_rx: float, vy: float = 0.0) -> tuple[float, float]:
        """Stationary racket (eq. 25's setting) with the rebound restoring the speed (e = 1)."""
        v_out = racket_rebound(
            np.array([0.0, vy, -v0]), np.zeros(3), normal_from_angles(theta_rx, 0.0), 1.0
        )
        t = 2 * v_out[2] / P.gravity
        return v_out[1] * t, math.atan2(v_out[1], v_out[2])

    d_theta = [(y_map(h)[i] - y_map(-h)[i]) / (2 * h) for i in range(2)]
    assert d_theta == pytest.approx(b, rel=1e-6)
    d_vy = [
        (y_map(0.0, h * v0)[i] - y_map(0.0, -h * v0)[i]) / (2 * h) for i in range(2)
    ]  # d/d theta_b
    assert d_vy == pytest.approx(a[:, 1], rel=1e-6)
    k = np.array([[P.k_yp, P.k_ytheta]])
    for v in (2.5, 2.9, 3.5):
        a, b = y_transition(v, P)
        assert max(abs(np.linalg.eigvals(a - np.outer(b, k)))) < 0.9
        assert (
            max(abs(np.linalg.eigvals(a + np.outer(b, k)))) > 1.0
        )  # the printed sign of (25) would diverge
    assert theta_rx_law(P.y_bd + 0.1, 0.0, P) < 0.0  # too far +y: face tilts toward -y


def test_predictions_27_to_29_match_exact_ballistics_in_both_cases():
    for w in (
        [0.7, -0.2, 0.8, 0.9, 0.1, 0.5],
        [0.85, -0.3, 0.7, -0.8, 0.0, -1.0],
        [0.5, -0.25, 0.6, 0.2, 0.0, 0.0],
    ):
        w = np.array(w, dtype=float)
        pred = predict_hit(w[:3], w[3:], P)
        t_fall, t_wall = _fly(w, P)
        exact = _state_at(w, t_fall, t_wall, P)
        assert pred.wall_ahead == (t_wall is not None)
        assert pred.time == pytest.approx(t_fall, abs=1e-12)
        assert pred.position == pytest.approx(exact[:3], abs=1e-12)
        assert pred.velocity == pytest.approx(exact[3:], abs=1e-12)


def test_eq11_reference_meets_the_ball_on_the_hitting_plane():
    w = np.array([0.6, -0.2, 0.9, -0.7, 0.1, 0.0])
    for s in np.linspace(0.0, 0.6, 7):
        ws = predict_ball(w, s)
        pos, vel, acc = racket_position_reference(ws[:3], ws[3:], 0.6, P.k_h, P)
        h = 1e-5
        pos_fd = [
            (
                racket_position_reference(
                    predict_ball(w, s + d)[:3], predict_ball(w, s + d)[3:], 0.6, P.k_h, P
                )[0]
            )
            for d in (h, -h)
        ]
        assert vel == pytest.approx((pos_fd[0] - pos_fd[1]) / (2 * h), abs=1e-8)
        if abs(ws[2] - P.p_h) < 1e-3:
            assert pos[2] == pytest.approx(ws[2], abs=2e-3)
    assert acc[2] == pytest.approx(P.k_h * P.gravity)


def test_wall_phase_starts_only_above_075_and_latches():
    assert not wall_phase_ready(0.74, P) and wall_phase_ready(0.76, P)
    law = WallLaw(P)
    law.command(np.array([0.65, -0.25, 0.6]), np.array([0.0, 0.0, 1.0]))       # apex 0.65
    assert not law.wall_phase
    law.command(
        np.array([0.65, -0.25, 0.6]), np.array([0.0, 0.0, -2.0])
    )  # apex 0.80 (already passed)
    assert law.wall_phase
    law.command(np.array([0.65, -0.25, 0.5]), np.array([0.0, 0.0, 0.5]))
    assert law.wall_phase
