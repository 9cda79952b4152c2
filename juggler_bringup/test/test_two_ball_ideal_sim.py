"""The two-juggle law closed around an ideal paddle (harness.two_ball_ideal_sim): anti-phase is a
stable fixed point with the phase regulation, neutral without it (the pure eqs. 15-16)."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_bringup.harness.two_ball_ideal_sim import released_pair_run
from juggler_control.two_juggle import (
    PhaseRegulation,
    SwitchGains,
    TwoJuggleLaw,
    blade_apex_positions,
)

POSITIONS = blade_apex_positions((0.0, 0.45), 0.2)
LAW = TwoJuggleLaw.at(POSITIONS)
#: eqs. 15-16 as printed: no phase regulation, no close-impacts rule
PURE = TwoJuggleLaw.at(POSITIONS, regulation=PhaseRegulation(gain=0.0),
                       switch_gains=SwitchGains(min_gap=0.0))
#: the close-impacts rule alone (the graph's --phase-gain 0 ablation)
UNREGULATED = TwoJuggleLaw.at(POSITIONS, regulation=PhaseRegulation(gain=0.0))


def _tail_error(
    law: TwoJuggleLaw, release: float, seconds: float = 8.0
) -> tuple[np.ndarray, object]:
    run = released_pair_run(law, release, seconds)
    assert not run.lost, run.lost
    return np.abs(run.anti_phase_errors()), run


def test_anti_phase_is_a_stable_fixed_point() -> None:
    """Released in anti-phase it stays; released 0.2 period off it returns, contracting each
    impact."""
    err, run = _tail_error(LAW, 0.5)
    assert err.max() < 2e-3
    err, run = _tail_error(LAW, 0.3)
    assert err[0] == pytest.approx(0.2, abs=0.05)
    assert err[-4:].max() < 5e-3
    assert err[4:8].max() < 0.5 * err[0:4].max()
    for ball in (0, 1):
        assert len(run.impact_times(ball)) >= 10
        np.testing.assert_allclose(run.apex_heights(ball)[-3:], 0.62, atol=3e-3)


def test_pure_eqs_15_16_keep_a_bad_release() -> None:
    """Without phase regulation the phase error is neutral: released near in-phase (0.05 period
    apart) the balls stay near in-phase (they fall almost together, which a real arm cannot serve);
    with it they reach anti-phase in the same time. The close-impacts rule alone moves the
    phase while the impacts are close, then the error is neutral again, far from anti-phase."""
    err_pure, _ = _tail_error(PURE, 0.05)
    err_reg, _ = _tail_error(LAW, 0.05)
    err_rule, _ = _tail_error(UNREGULATED, 0.05)
    assert err_pure[-4:].min() > 0.4
    assert err_reg[-4:].max() < 0.03
    assert err_rule[-4:].min() > 0.1 and np.ptp(err_rule[-4:]) < 2e-3
