"""Which tracked ball the law juggles at which set point, and which balls it lets go. No ROS
imports.

The two-juggle has two set points (slots 0 and 1, each an apex point). A track id keeps the slot it
was given for as long as it is in play, so the observer's ids decide identity (they never swap),
and a new track takes the free slot whose apex is nearest to it horizontally (the second ball is
released at its own apex point). A ball is out of play -- let go, the other juggled alone -- when
the observer reports it lost, or once it is ``drop_margin`` below the impact height (it fell past
the paddle), or outside ``max_radius`` of its apex horizontally (kicked out of reach) -- for
``let_go_after`` seconds on end: an observer state that runs a few frames through the paddle
before the first post-impact measurement corrects it (a missed impact prediction, measured: 16 ms
at 0.02 m below the paddle) must not cost the ball. With one slot the same holds: a lost ball is
let go and the slot goes to the next track (a ball dropped in anew), so the paddle leaves the
old ball on the floor and waits under the apex point for the new one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

Array = np.ndarray


@dataclass
class JuggleSlots:
    apex_positions: list[tuple[float, float]]
    impact_height: float
    drop_margin: float = 0.05
    max_radius: float = 0.35
    let_go_after: float = 0.1
    slot_of: dict[int, int] = field(default_factory=dict)   # track id -> slot
    let_go: dict[int, str] = field(default_factory=dict)  # track id -> why it is out of play
    out_since: dict[int, float] = field(
        default_factory=dict
    )  # track id -> first time seen out of play

    def _out_of_play(self, w: Array, slot: int) -> str | None:
        if w[2] < self.impact_height - self.drop_margin:
            return (
                f"{self.impact_height - w[2]:.3f} m below the impact height (fell past the paddle)"
            )
        ax, ay = self.apex_positions[slot]
        r = math.hypot(w[0] - ax, w[1] - ay)
        if r > self.max_radius:
            return (
                f"{r:.3f} m from its apex point > max_radius {self.max_radius:.3f} m (out of reach)"
            )
        return None

    def assign(
        self, balls: dict[int, Array], t: float
    ) -> tuple[dict[int, int], list[tuple[int, str]]]:
        """balls: track id -> state at time t (s; tracked, not lost). Returns (slot -> id in play,
        newly let go).

        A ball let go stays let go (a track that comes back in play is a new id from the observer).
        """
        for tid in [t for t in self.slot_of if t not in balls]:
            del self.slot_of[tid]
        newly: list[tuple[int, str]] = []
        for tid in sorted(balls):
            if tid in self.let_go:
                continue
            if tid not in self.slot_of:
                free = [
                    s for s in range(len(self.apex_positions)) if s not in self.slot_of.values()
                ]
                if not free:
                    continue
                w = balls[tid]
                self.slot_of[tid] = min(
                    free,
                    key=lambda s: math.hypot(
                        w[0] - self.apex_positions[s][0], w[1] - self.apex_positions[s][1]
                    ),
                )
            why = self._out_of_play(balls[tid], self.slot_of[tid])
            if why is None:
                self.out_since.pop(tid, None)
            elif t - self.out_since.setdefault(tid, t) >= self.let_go_after:
                self.let_go[tid] = why
                newly.append((tid, why))
                del self.slot_of[tid]
        return {s: t for t, s in self.slot_of.items()}, newly


__all__ = ['JuggleSlots']
