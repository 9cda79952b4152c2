"""Eqs. (12)-(24) re-derived numerically on the exact closed loop (ideal racket, ballistic ball,
wall): fixed point x_bd with multiplier (1 + e_w)(l / x_bd - 1), convergence exactly inside eq.
(24), 500+
consecutive wall hits under measurement noise, and the height loop holding the apex."""

from dataclasses import replace

import numpy as np
import pytest

from juggler_bringup.harness.ideal_wall_sim import (
    WallSimConfig,
    hit_point_map,
    simulate,
    start_state,
    steady_incoming_velocity,
    sweep_x_bd,
)
from juggler_control.wall_law import PAPER, WallLawParams, closed_loop_multiplier, x_bd_range

P = WallLawParams()
RELEASE = np.array([0.65, -0.25, 0.6, 0.0, 0.0, 0.0])   # ball released above the racket (sec. 5)


@pytest.mark.parametrize('params', [P, PAPER], ids=['height-loop', 'paper'])
@pytest.mark.parametrize('x_bd', [0.62, 0.65, 0.75, 0.85])
def test_hit_point_map_has_fixed_point_x_bd_and_the_eq20_multiplier(params, x_bd):
    p = replace(params, x_bd=x_bd)
    v = steady_incoming_velocity(p)
    x_next, _ = hit_point_map(x_bd, v, p)
    assert x_next == pytest.approx(x_bd, abs=1e-12)
    h = 1e-6
    slope = (hit_point_map(x_bd + h, v, p)[0] - hit_point_map(x_bd - h, v, p)[0]) / (2 * h)
    assert slope == pytest.approx(closed_loop_multiplier(p), abs=1e-6)


def test_sweep_converges_exactly_inside_the_eq24_range():
    lo, hi = x_bd_range(P)
    assert (
        lo == pytest.approx(0.5907, abs=1e-4) and hi > P.l
    )  # the upper bound lies behind the wall
    values = np.array([0.50, 0.55, 0.58, 0.60, 0.62, 0.65, 0.70, 0.75, 0.80, 0.85])
    sweep = sweep_x_bd(values, P, hits=80)
    assert np.array_equal(sweep.converged, sweep.in_range)
    assert np.array_equal(sweep.in_range, values > lo)
    for k in range(len(values)):
        e = sweep.errors[:, k]
        e = e[np.isfinite(e)]
        assert e[1] / e[0] == pytest.approx(
            sweep.multiplier[k], rel=1e-3
        )  # the first step is eq. (20)'s
        if not sweep.in_range[k]:
            assert sweep.completed[k] < 80 and abs(e[-1]) > 0.1  # driven out of the workspace


def test_500_consecutive_wall_hits_with_measurement_noise():
    cfg = WallSimConfig(noise_position=0.003, noise_velocity=0.01, seed=1)
    run = simulate(P, RELEASE, 560, cfg)
    assert run.failure is None
    assert run.consecutive_wall_hits() >= 500
    assert (
        not run.hits[0].wall_phase and run.hits[-1].wall_phase
    )  # paddle phase first, then the wall
    hp = run.hit_points()[5:, :2] - [P.x_bd, P.y_bd]  # after the first few transients
    assert np.all(np.abs(hp.mean(axis=0)) < 0.02)
    assert np.all(np.sqrt((hp**2).mean(axis=0)) < 0.02)
    assert np.sqrt((hp**2).sum(axis=1).mean()) < 0.02                     # radial RMS too


@pytest.mark.parametrize('apex', [0.80, 0.90, 1.00])
def test_height_loop_holds_the_apex(apex):
    p = replace(P, apex_height=apex)
    run = simulate(
        p,
        start_state(p, p.x_bd + 0.03, p.y_bd - 0.02),
        200,
        WallSimConfig(0.003, 0.01, seed=2),
        wall_phase=True,
    )
    assert run.failure is None
    apexes = run.apexes()[10:]
    assert abs(apexes.mean() - apex) < 0.005 and apexes.std() < 0.01
    assert all(p.k_h_min < h.command.k_h < p.k_h_max for h in run.hits)


def test_paper_law_without_the_height_loop_lets_the_apex_run_away():
    """(1 + e)(1 + k_h) = 2.21 > 2: without drag a constant k_h = 0.2 pumps the ball up every hit,
    while the x loop still holds x_bd (the paper: 'can adjust the ball height but not control
    it')."""
    run = simulate(PAPER, start_state(PAPER, PAPER.x_bd + 0.02), 20, wall_phase=True)
    apexes = run.apexes()
    assert apexes[-1] - PAPER.p_h > 10 * (apexes[0] - PAPER.p_h)
    assert abs(run.hits[-1].position[0] - PAPER.x_bd) < 1e-3
