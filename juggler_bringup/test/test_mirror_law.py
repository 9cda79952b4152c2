"""Eqs. (10)-(14): the spatial mirror law in closed loop with an ideal paddle and eq. (3)
impacts."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from juggler_bringup.harness import ideal_paddle_sim as sim
from juggler_control.impact_model import GRAVITY, predict_ball
from juggler_control.mirror_law import (
    BALL_RADIUS,
    MirrorLaw,
    MirrorLawGains,
    ball_joint_coordinates,
    flow_derivatives,
    kappa0_for_restitution,
)
from juggler_description.buehgler_kinematics import paddle_normal

ALPHA = 0.8
LAW = MirrorLaw()  # apex 0.6 m above (0, 0.45)


def falling_state(law: MirrorLaw) -> np.ndarray:
    return predict_ball(sim.apex_to_state(sim.fixed_point(law)), 0.2)


def test_default_kappa0_matches_restitution() -> None:
    assert MirrorLawGains().kappa0 == pytest.approx(kappa0_for_restitution(ALPHA))


def test_ball_rates_are_exact() -> None:
    """phidot_b and rhodot_b (eq. 13's derivatives) against differences along the flight."""
    w = np.array([0.2, 0.4, 0.5, 0.3, -0.2, 1.0])
    h = 1e-6
    c = ball_joint_coordinates(w)
    cp, cm = ball_joint_coordinates(predict_ball(w, h)), ball_joint_coordinates(predict_ball(w, -h))
    assert c.phi_dot == pytest.approx((cp.phi - cm.phi) / (2 * h), abs=1e-8)
    assert c.rho_dot == pytest.approx((cp.rho - cm.rho) / (2 * h), abs=1e-8)
    assert c.rho == pytest.approx(-math.sqrt(0.2**2 + 0.4**2 - 0.12**2))


def test_reference_derivatives_along_the_flight() -> None:
    """qd, qdd are the time derivatives of q(t) = m(w(t)): check against a much finer stencil."""
    w = np.array([0.05, 0.5, 0.4, 0.1, -0.05, -2.0])
    q, qd, qdd = LAW.reference(w)
    _, qd_fine, qdd_fine = flow_derivatives(LAW.position, w, h=5e-4)
    np.testing.assert_allclose(qd, qd_fine, atol=1e-8)
    np.testing.assert_allclose(qdd, qdd_fine, atol=2e-6)
    # (i): q1 = phi_b, so qd1 = phidot_b exactly.
    assert qd[0] == pytest.approx(ball_joint_coordinates(w).phi_dot, abs=1e-9)
    np.testing.assert_allclose(q, LAW.position(w), atol=0)


def test_vertical_one_juggle_is_fixed_point() -> None:
    """(a) Eq. (10) is a fixed point of eq. (11): start on it, stay within 1e-6 m for 6 bounces."""
    a_star = sim.fixed_point(LAW)
    apexes = sim.simulate_apexes(LAW, a_star, 6, ALPHA)
    assert np.max(np.abs(apexes - a_star)) < 1e-6
    # The impact happens with the paddle horizontal, ball centre one radius above it.
    imp = sim.next_impact(LAW, sim.apex_to_state(a_star), ALPHA)
    np.testing.assert_allclose(paddle_normal(imp.q), [0, 0, 1], atol=1e-7)
    assert imp.w_before[2] == pytest.approx(LAW.geom.dg + BALL_RADIUS, abs=1e-7)


@pytest.mark.parametrize('apex_height, apex_position', [
    (0.6, (0.0, 0.45)), (0.6, (0.30, -0.05)), (0.5, (-0.35, -0.35)), (0.8, (0.2, 0.55)),
])
def test_converges_from_perturbed_states(
    apex_height: float, apex_position: tuple[float, float]
) -> None:
    """(b) From perturbed apexes across the annulus: apex height within 1 cm, position within 2
    cm."""
    law = MirrorLaw(apex_height=apex_height, apex_position=apex_position)
    rng = np.random.default_rng(int(100 * apex_height))
    for _ in range(3):
        a0 = sim.fixed_point(law) + rng.uniform(
            [-0.05, -0.05, -0.15, -0.15, -0.15], [0.05, 0.05, 0.15, 0.15, 0.15]
        )
        last = sim.simulate_apexes(law, a0, 20, ALPHA)[-1]
        assert abs(last[2] - apex_height) < 0.01
        assert np.hypot(*(last[:2] - np.asarray(apex_position))) < 0.02


def test_linearised_return_map_is_stable() -> None:
    """(c) Spectral radius of the apex return map's Jacobian at the fixed point < 1 (it is
    ~0.62)."""
    jac = sim.return_map_jacobian(LAW, alpha=ALPHA)
    rho = sim.spectral_radius(jac)
    assert rho < 0.7
    # Vertical energy decouples: d(z')/d(z) = 1 - (1 + alpha) kappa1 V*^2 with V*^2 = 2 g (h -
    # z_impact).
    v2 = 2 * GRAVITY * (LAW.apex_height - LAW.geom.dg - BALL_RADIUS)
    assert jac[2, 2] == pytest.approx(1 - (1 + ALPHA) * LAW.gains.kappa1 * v2, abs=1e-4)


def test_period_doubling_in_kappa1() -> None:
    """(d) Fig. 4: past kappa1* = 2 / ((1 + alpha) V*^2) ~ 0.107 the one-juggle becomes period
    two."""
    v2 = 2 * GRAVITY * (LAW.apex_height - LAW.geom.dg - BALL_RADIUS)
    kappa1_star = 2 / ((1 + ALPHA) * v2)
    at_threshold = MirrorLaw(gains=replace(LAW.gains, kappa1=kappa1_star))
    assert sim.return_map_jacobian(at_threshold, alpha=ALPHA)[2, 2] == pytest.approx(-1.0, abs=1e-4)
    below, above = sim.apex_height_sweep(LAW, 'kappa1', [0.09, 0.115], transient=30, record=4)
    np.testing.assert_allclose(below, LAW.apex_height, atol=1e-3)
    assert abs(above[0] - above[1]) > 0.2                    # two distinct apex heights ...
    np.testing.assert_allclose(above[:2], above[2:], atol=1e-3)  # ... alternating: period two


def test_law_stays_finite_for_unreachable_balls() -> None:
    """A ball over joint 1 (inside the r < d2 cylinder) still gives a finite reference."""
    for w in (
        np.array([0.0, 0.0, 0.4, 0.0, 0.0, -1.0]),
        np.array([0.05, -0.03, 0.3, 0.2, 0.1, 1.0]),
    ):
        q, qd, qdd = LAW.reference(w)
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))
