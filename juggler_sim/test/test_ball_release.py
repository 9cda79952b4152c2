"""The second ball's release time from the first ball's impacts (juggler_sim.ball_release)."""

from __future__ import annotations

import pytest

from juggler_sim.ball_release import ScheduledRelease


def test_release_at_the_chosen_phase_after_the_nth_impact() -> None:
    r = ScheduledRelease(
        ball_id=1, after_impacts=2, phase_difference=0.25, position=[0.0, 0.55, 0.62]
    )
    vz = 3.27
    r.on_impact(1, 'paddle', 0.5, vz)       # another ball: ignored
    r.on_impact(0, 'floor', 0.6, vz)        # not the paddle: ignored
    r.on_impact(0, 'paddle', 1.0, vz)
    assert r.release_time is None
    r.on_impact(0, 'paddle', 1.67, vz)
    T = 2 * vz / 9.81
    assert r.release_time == pytest.approx(1.67 + T / 2 + 0.25 * T)
    assert (
        not r.due(r.release_time - 1e-3) and r.due(r.release_time) and not r.due(r.release_time + 1)
    )


def test_phase_from_the_seed_is_reproducible() -> None:
    a = ScheduledRelease(1, 4, -1.0, [0, 0.5, 0.6], seed=3)
    b = ScheduledRelease(1, 4, -1.0, [0, 0.5, 0.6], seed=3)
    c = ScheduledRelease(1, 4, -1.0, [0, 0.5, 0.6], seed=4)
    assert (
        0.0 <= a.phase_difference < 1.0
        and a.phase_difference == b.phase_difference != c.phase_difference
    )
    with pytest.raises(ValueError, match='x y z'):
        ScheduledRelease(1, 4, 0.3, [0.0, 0.5])
