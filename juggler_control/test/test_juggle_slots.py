"""Which ball gets which set point, and when a ball is let go (the two-juggle falls back to one)."""

from __future__ import annotations

import numpy as np

from juggler_control.juggle_slots import JuggleSlots

APEXES = [(0.03, 0.35), (-0.03, 0.55)]


def ball(x: float, y: float, z: float, vz: float = 0.0) -> np.ndarray:
    return np.array([x, y, z, 0.0, 0.0, vz])


def test_ids_keep_their_set_point_and_a_fallen_ball_is_let_go() -> None:
    slots = JuggleSlots(APEXES, impact_height=0.07)
    in_play, let_go = slots.assign({4: ball(0.03, 0.35, 0.6)}, 0.0)
    assert in_play == {0: 4} and not let_go
    in_play, _ = slots.assign({4: ball(-0.02, 0.5, 0.3), 5: ball(-0.03, 0.55, 0.62)}, 0.1)
    assert in_play == {0: 4, 1: 5}                 # 4 keeps slot 0 though it is now nearer slot 1
    fallen = {4: ball(0.03, 0.35, 0.01, -3.0), 5: ball(-0.03, 0.55, 0.5)}
    in_play, let_go = slots.assign(fallen, 0.2)
    assert in_play == {0: 4, 1: 5} and not let_go  # a glimpse below the paddle is not a drop
    in_play, _ = slots.assign({4: ball(0.03, 0.35, 0.1), 5: ball(-0.03, 0.55, 0.5)}, 0.25)
    in_play, let_go = slots.assign(fallen, 0.3)
    assert in_play == {0: 4, 1: 5} and not let_go  # back in play in between: the clock restarts
    in_play, let_go = slots.assign(fallen, 0.4)
    assert in_play == {1: 5} and [tid for tid, _ in let_go] == [4] and 'below' in let_go[0][1]
    in_play, let_go = slots.assign({4: ball(0.03, 0.35, 0.5), 5: ball(-0.03, 0.55, 0.5)}, 0.5)
    assert in_play == {1: 5} and not let_go        # a ball let go stays let go
    slots.assign({5: ball(0.5, 0.55, 0.5)}, 0.6)
    in_play, let_go = slots.assign({5: ball(0.5, 0.55, 0.5)}, 0.8)
    assert in_play == {} and 'out of reach' in let_go[0][1]


def test_one_set_point_lets_a_lost_ball_go_for_the_next() -> None:
    """One ball on the floor (its track still coasting) and a new one dropped in: the slot goes
    to the new one once the old has been out of play for let_go_after (it held it before)."""
    slots = JuggleSlots(APEXES[:1], impact_height=0.07)
    in_play, let_go = slots.assign({0: ball(0.0, 0.3, -0.5), 1: ball(0.03, 0.35, 0.5)}, 0.0)
    assert in_play == {0: 0} and not let_go
    in_play, let_go = slots.assign({0: ball(0.0, 0.3, -0.5), 1: ball(0.03, 0.35, 0.5)}, 0.2)
    assert in_play == {0: 1} and [tid for tid, _ in let_go] == [0] and 'below' in let_go[0][1]
    in_play, let_go = slots.assign({1: ball(0.03, 0.35, 0.2, -2.0)}, 0.3)
    assert in_play == {0: 1} and not let_go
