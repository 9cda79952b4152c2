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
    close_impact_blend,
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


def _falling(position, t_to_impact: float, z_c: float) -> np.ndarray:
    """A ball on the 0.62 m flight, ``t_to_impact`` s before it reaches z_c (negative: after)."""
    v0 = math.sqrt(2 * GRAVITY * (0.62 - z_c))
    struck = np.array([position[0], position[1], z_c, 0.0, 0.0, v0])
    return predict_ball(struck, 2 * v0 / GRAVITY - t_to_impact)


def test_close_impacts_are_struck_with_a_blended_pose() -> None:
    """Two balls 15 ms apart (the in-phase release's second impacts): eq. (16) alone swings s
    from 1 to 0 between the impacts; with the close-impacts rule s stays near 1/2 and moves
    continuously; T / 2 apart (two-juggling) the rule changes nothing."""
    z_c = LAW.z_c
    gap = 0.015
    off = TwoJuggleLaw.at(POSITIONS, switch_gains=SwitchGains(min_gap=0.0))
    ts = np.arange(-0.04, 0.04 + 1e-9, 0.001)          # ball 0's impact at 0, ball 1's at gap
    pairs = [(_falling(POSITIONS[0], -t, z_c), _falling(POSITIONS[1], gap - t, z_c)) for t in ts]
    pure = np.array([off.switch_value(a, b) for a, b in pairs])
    blended = np.array([LAW.switch_value(a, b) for a, b in pairs])
    between = (ts >= -1e-9) & (ts <= gap + 1e-9)
    # eq. (16) alone holds ball 0's law until ball 1 is a ms away, then swings in one step
    assert np.abs(np.diff(pure[between])).max() > 0.3
    u = gap / SwitchGains().min_gap
    assert np.abs(blended[between] - 0.5).max() <= 0.5 * u * u * (3 - 2 * u) + 1e-12
    assert np.abs(np.diff(blended)).max() < 0.05                   # continuous, no jump
    half = 0.5 * 2 * math.sqrt(2 * GRAVITY * (0.62 - z_c)) / GRAVITY
    for t in (-0.1, 0.0, 0.001, 0.2):
        a, b = _falling(POSITIONS[0], -t, z_c), _falling(POSITIONS[1], half - t, z_c)
        assert LAW.switch_value(a, b) == off.switch_value(a, b)
    assert close_impact_blend(0.9, 0.0, 0.05) == 0.5
    assert close_impact_blend(0.9, 0.05, 0.05) == 0.9
    assert close_impact_blend(0.9, 0.025, 0.05) == pytest.approx(0.5 + 0.4 * 0.5)
