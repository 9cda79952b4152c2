"""Kicks scheduled in the simulated world from the ball's own impacts (juggler_sim.ball_kick)."""

from __future__ import annotations

import math

import pytest

from juggler_sim.ball_kick import Kick, KickSchedule, kick_schedule_values


def test_kick_halfway_up_the_rise_after_the_nth_paddle_impact() -> None:
    s = KickSchedule.from_flat([1, 2, 0.2, 0.0, 0.0, 0, 1, 0.0, -0.2, 0.0])
    vz = 3.28
    s.on_impact(1, 'floor', 0.2, vz)          # not the paddle: not counted
    s.on_impact(1, 'paddle', 0.5, vz)         # ball 1's first: nothing for it
    s.on_impact(0, 'paddle', 0.8, vz)         # ball 0's first: its kick
    s.on_impact(1, 'paddle', 1.2, vz)         # ball 1's second: its kick
    rise = (1.0 - 1.0 / math.sqrt(2.0)) * vz / 9.81
    assert [p.time for p in s.pending] == pytest.approx([0.8 + rise, 1.2 + rise])
    assert s.next_time() == pytest.approx(0.8 + rise)
    assert s.due(0.8 + rise - 1e-6) == []
    first = s.due(0.8 + rise)
    assert [p.kick.ball_id for p in first] == [0] and first[0].kick.delta_velocity == (0, -0.2, 0)
    assert [p.kick.ball_id for p in s.due(10.0)] == [1] and s.due(10.0) == []
    # speed at the kick: f of the speed after the impact (1/sqrt 2: half the rise's height)
    assert vz - 9.81 * rise == pytest.approx(vz / math.sqrt(2.0))


def test_a_falling_ball_is_not_kicked_and_bad_schedules_are_refused() -> None:
    s = KickSchedule([Kick(0, 1, (0.2, 0.0, 0.0))])
    s.on_impact(0, 'paddle', 1.0, -0.1)
    assert s.pending == [] and len(s.skipped) == 1
    with pytest.raises(ValueError, match='5 numbers per kick'):
        KickSchedule.from_flat([0, 1, 0.2, 0.0])
    with pytest.raises(ValueError, match='n >= 1'):
        KickSchedule([Kick(0, 0, (0.2, 0.0, 0.0))])
    with pytest.raises(ValueError, match='rise fraction'):
        KickSchedule([], rise_fraction=1.0)


def test_flat_form_round_trip() -> None:
    kicks = [Kick(0, 10, (0.1, -0.2, 0.0)), Kick(1, 16, (0.0, 0.2, 0.0))]
    assert KickSchedule.from_flat(kick_schedule_values(kicks)).kicks == kicks
