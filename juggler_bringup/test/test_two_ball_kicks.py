"""Scoring a two-ball kick: the kicked ball's window and the other ball's drops in it."""

from __future__ import annotations

import math

from juggler_bringup.scoring import Impact
from juggler_bringup.two_ball_experiments import _dropped_between, _window_end


def _impacts(*events: tuple[float, str]) -> list[Impact]:
    z = (0.0, 0.0, 0.0)
    return [Impact(t, 0, body, z, z, z) for t, body in events]


def test_window_end_is_the_nth_strike_after_the_kick() -> None:
    mine = _impacts((1.0, 'paddle'), (1.7, 'paddle'), (2.4, 'paddle'), (3.1, 'paddle'))
    assert _window_end(mine, 1.2, 2) == 2.4
    assert _window_end(mine, 1.2, 3) == 3.1
    assert math.isinf(_window_end(mine, 1.2, 4))      # the run ended first


def test_only_a_floor_contact_after_a_strike_inside_the_window_is_a_drop() -> None:
    other = _impacts((1.0, 'paddle'), (1.7, 'paddle'), (2.5, 'floor'), (2.6, 'floor'))
    assert not _dropped_between(other, 0.5, 2.4)
    assert _dropped_between(other, 0.5, 2.5)
    assert not _dropped_between(other, 2.55, 3.0)     # floor after floor: the same drop
