"""Experiment statistics of bag_analysis on synthetic apexes and impacts (no bag, no graph)."""

from __future__ import annotations

import math

import pytest

from juggler_bringup.bag_analysis import (
    Apex,
    Impact,
    apex_errors,
    apex_stats,
    distinct_levels,
    flights_after,
    kick_outcome,
    settling_index,
)

SET_POINT = (0.0, 0.45, 0.62)
ZERO = (0.0, 0.0, 0.0)


def _impact(t: float, body: str = 'paddle') -> Impact:
    return Impact(t, 0, body, (0.0, 0.45, 0.07), ZERO, ZERO)


def _apex(t: float, x: float = 0.0, z: float = 0.62, body: str | None = 'paddle') -> Apex:
    return Apex(t, (x, 0.45, z), body)


def test_apex_errors_are_signed_height_and_horizontal_distance() -> None:
    height, horizontal = apex_errors([_apex(1.0, x=0.03, z=0.60)], SET_POINT)
    assert height[0] == pytest.approx(-0.02)
    assert horizontal[0] == pytest.approx(0.03)


def test_apex_stats_skip_the_first_flights_and_ignore_releases() -> None:
    apexes = [_apex(0.0, z=0.62, body=None)] + [_apex(k, z=0.5) for k in range(1, 4)] + \
        [_apex(k, x=0.01, z=0.63) for k in range(4, 8)]
    stats = apex_stats(apexes, SET_POINT, skip=3)
    assert stats.flights == 4
    assert stats.height_mean == pytest.approx(0.63)
    assert stats.height_rms_error == pytest.approx(0.01)
    assert stats.horizontal_rms_error == pytest.approx(0.01)
    assert apex_stats(apexes, SET_POINT, skip=10).flights == 0


def test_flights_after_a_change_start_with_the_next_impact() -> None:
    impacts = [_impact(t) for t in (0.0, 1.0, 2.0, 3.0)]
    apexes = [_apex(t + 0.5) for t in (0.0, 1.0, 2.0, 3.0)]
    assert [a.t for a in flights_after(apexes, impacts, 1.2)] == [2.5, 3.5]


@pytest.mark.parametrize('errors, expected', [
    ([0.1, 0.05, 0.005, 0.001], 2),
    ([0.001, 0.001], 0),
    ([0.001, 0.05, 0.001], 2),
    ([0.001, 0.05], None),
    ([], None),
])
def test_settling_index(errors: list[float], expected: int | None) -> None:
    assert settling_index(errors, 0.01) == expected


def test_distinct_levels_separate_a_period_two_orbit() -> None:
    period_one = [0.62 + 0.003 * math.sin(k) for k in range(15)]
    period_two = [0.58 + 0.08 * (k % 2) + 0.002 * math.cos(k) for k in range(15)]
    assert len(distinct_levels(period_one)) == 1
    levels = distinct_levels(period_two)
    assert levels == pytest.approx([0.58, 0.66], abs=0.003)
    assert distinct_levels([]) == []


def _kicked_run(horizontal: list[float], floor_at: int | None = None
                ) -> tuple[list[Impact], list[Apex]]:
    """Impact k at t = k; the kick at t = 10.2 (rising); apex of flight k at t = k + 0.5."""
    impacts = [_impact(float(k), 'floor' if k == floor_at else 'paddle') for k in range(25)]
    apexes = [_apex(k + 0.5, x=horizontal[k - 10] if 10 <= k < 10 + len(horizontal) else 0.0)
              for k in range(25)]
    return impacts, apexes


def test_a_kick_recovers_when_the_last_flight_of_the_window_is_back() -> None:
    horizontal = [0.08, 0.05, 0.03, 0.015, 0.01, 0.005, 0.004, 0.003, 0.002, 0.001]
    impacts, apexes = _kicked_run(horizontal)
    outcome = kick_outcome(impacts, apexes, 10.2, SET_POINT, window=10)
    assert (outcome.strikes, outcome.dropped, outcome.complete, outcome.recovered) == \
        (10, False, True, True)
    assert outcome.peak_horizontal_error == pytest.approx(0.08)
    assert outcome.final_horizontal_error == pytest.approx(0.001)
    assert outcome.flights_to_recover == 3


def test_a_drop_in_the_window_fails_the_kick() -> None:
    impacts, apexes = _kicked_run([0.08] * 10, floor_at=14)
    outcome = kick_outcome(impacts, apexes, 10.2, SET_POINT, window=10)
    assert outcome.dropped and outcome.complete and not outcome.recovered
    assert outcome.strikes == 3


def test_a_run_that_ends_in_the_window_is_incomplete() -> None:
    impacts, apexes = _kicked_run([0.0] * 10)
    outcome = kick_outcome(impacts[:15], apexes[:15], 10.2, SET_POINT, window=10)
    assert not outcome.complete and not outcome.recovered


def test_observer_accuracy_of_a_ball_that_never_met_an_impact() -> None:
    import numpy as np

    from juggler_bringup.bag_analysis.observer import ObserverError, score_accuracy
    error = ObserverError(0, 0, 0, 0.0, 0.0, 0.0)
    ts = np.arange(0.0, 1.0, 0.002)
    frames = np.floor((ts - 0.02) * 60.0) / 60.0
    score_accuracy(error, ts, np.where(frames > 0, frames, 0.0), np.full(ts.shape, 0.003),
              np.full(ts.shape, 0.02), np.zeros(0))
    assert error.in_flight_position_rms == pytest.approx(0.003)
    assert error.impacts_evaluated == 0


def test_states_at_an_impact_are_not_in_flight() -> None:
    """A state within IMPACT_GUARD before an impact describes the contact; those within 3 frames
    after it lag the camera. Only the others are in flight."""
    import numpy as np

    from juggler_bringup.bag_analysis.observer import IMPACT_GUARD, ObserverError, score_accuracy
    error = ObserverError(0, 0, 0, 0.0, 0.0, 0.0)
    ts = np.arange(0.0, 1.0, 0.002)
    frames = np.floor((ts - 0.02) * 60.0) / 60.0
    t_impact = 0.5011
    guard = (ts < t_impact) & (ts >= t_impact - IMPACT_GUARD)
    after = (ts > t_impact) & (np.where(frames > 0, frames, 0.0) - 3 / 60 <= t_impact)
    ep = np.where(guard | after, 1.0, 0.003)     # wrong only where the state is not in flight
    score_accuracy(error, ts, np.where(frames > 0, frames, 0.0), ep, np.full(ts.shape, 0.02),
              np.array([t_impact]))
    assert guard.sum() == 1 and after.sum() > 30
    assert error.in_flight_position_rms == pytest.approx(0.003)


def test_orbit_period_of_noisy_period_one_two_and_chaos() -> None:
    from juggler_bringup.bag_analysis import orbit_period
    noise = [0.004 * math.sin(3.1 * k) for k in range(15)]
    assert orbit_period([0.62 + e for e in noise]) == 1
    assert orbit_period([(0.39 if k % 2 else 0.77) + 3 * e for k, e in enumerate(noise)]) == 2
    x, chaos = 0.3, []
    for _ in range(15):
        x = 3.99 * x * (1 - x)
        chaos.append(0.2 + 0.7 * x)
    assert orbit_period(chaos) is None


def test_apex_levels_of_a_period_two_orbit_are_its_phase_means() -> None:
    from juggler_bringup.bag_analysis import apex_levels
    heights = [0.39 + 0.01 * (k % 4 == 1) if k % 2 else 0.77 for k in range(16)]
    period, levels = apex_levels(heights)
    assert period == 2
    assert levels == pytest.approx([0.395, 0.77])
