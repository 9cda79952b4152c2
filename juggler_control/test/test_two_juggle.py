"""Eqs. (15)-(16) and the phase regulation: the phase, the switch's shape and the reference at an
impact (the closed loop with an ideal paddle: juggler_bringup/test/test_two_ball_ideal_sim.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from juggler_control.impact_model import GRAVITY, predict_ball
from juggler_control.two_juggle import (
    PhaseRegulation,
    SwitchGains,
    TwoJuggleLaw,
    blade_apex_positions,
    phase,
    predicted_phase_at_impact,
    switch,
    urgency,
)

POSITIONS = blade_apex_positions((0.0, 0.45), 0.2)
LAW = TwoJuggleLaw.at(POSITIONS)
PURE = TwoJuggleLaw.at(POSITIONS, regulation=PhaseRegulation(gain=0.0))


def test_phase_is_linear_in_time_from_minus_one_to_one() -> None:
    z_c = LAW.z_c
    v0 = math.sqrt(2 * GRAVITY * 0.55)
    w = np.array([0.0, 0.45, z_c, 0.0, 0.0, v0])    # just struck, at the impact height
    T = 2 * v0 / GRAVITY
    ts = np.linspace(0.0, T, 9)
    eps = [phase(predict_ball(w, t), z_c) for t in ts]
    np.testing.assert_allclose(eps, -1 + 2 * ts / T, atol=1e-12)


def test_urgency_and_switch_shape() -> None:
    g = SwitchGains()
    assert urgency(1.0, g) == 1.0 and urgency(-1.0, g) == 1.0
    assert urgency(0.999, g) > 0.99 and urgency(-0.999, g) > 0.99
    eps_zero = -2 / math.pi * math.atan(g.kb)           # its zero: during the rise, before the apex
    assert urgency(eps_zero, g) == pytest.approx(0.0, abs=1e-15) and eps_zero < 0
    grid = np.linspace(0, 1, 11)
    values = np.array([[switch(a, b) for b in grid] for a in grid])
    assert values.min() >= 0.0 and values.max() <= 1.0
    assert all(
        switch(1.0, b) == pytest.approx(1.0, abs=1e-4) for b in grid[:-1]
    )  # s = 1 when sigma_0 = 1
    assert all(
        switch(a, 1.0) == pytest.approx(0.0, abs=1e-4) for a in grid[:-1]
    )  # s = 0 when sigma_1 = 1
    assert switch(1.0, 1.0) == pytest.approx(0.5)


def test_paddle_follows_the_ball_about_to_be_struck() -> None:
    """At ball i's impact s is i's choice with zero slope: q and qd are m_i's alone."""
    z_c = LAW.z_c
    v0 = math.sqrt(2 * GRAVITY * (0.62 - z_c))
    x0, y0 = POSITIONS[0]
    x1, y1 = POSITIONS[1]
    w0 = np.array([x0, y0, z_c + 1e-4, 0.0, 0.0, -v0])   # ball 0 about to hit
    w1 = np.array([x1, y1, 0.62, 0.0, 0.0, 0.0])           # ball 1 at its apex
    assert LAW.switch_value(w0, w1) > 1 - 1e-5
    q, qd, _ = LAW.reference(w0, w1)
    q0, qd0, _ = LAW.laws[0].reference(w0)
    np.testing.assert_allclose(q, q0, atol=1e-5)
    np.testing.assert_allclose(qd, qd0, atol=2e-3)
    assert predicted_phase_at_impact(w0, w1, z_c) == pytest.approx(0.0, abs=1e-3)   # anti-phase
