"""When and where the second ball is released into a running juggle (the human hand of sec. 4). No
ROS.

Rizzi & Koditschek 1992, sec. 4: a second ball introduced while the first is juggled, released at
some phase of the first. Here the release is part of the simulated world: after the first ball's
``after_impacts``-th paddle impact, the second ball is put at rest at ``position`` (its apex) at

    t_release = t_apex0 + d T,   t_apex0 = t_impact + vz / g,   T = 2 vz / g,

vz the first ball's vertical speed after that impact, d the phase difference of the pair at
release in periods (0 = in phase: both at their apexes together; 0.5 = anti-phase: the second at
its apex when the first is struck). A negative d draws it uniformly from [0, 1) with the seed.
Computed from the simulator's own impact events, so a lockstep run releases at the same tick every
time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from juggler_interfaces.ballistics import GRAVITY


@dataclass
class ScheduledRelease:
    ball_id: int
    after_impacts: int
    phase_difference: float
    position: np.ndarray
    first_ball: int = 0
    body: str = 'paddle'
    seed: int = 0
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        if self.phase_difference < 0.0:
            self.phase_difference = float(np.random.default_rng(self.seed).uniform(0.0, 1.0))
        self.position = np.asarray(self.position, float)
        if self.position.shape != (3,):
            raise ValueError(f'release position needs x y z (m), got {self.position.tolist()}')
        self.impacts_seen = 0
        self.release_time: float | None = None
        self.released = False

    def on_impact(self, ball_id: int, body: str, t: float, vz_after: float) -> None:
        """Feed every impact event; schedules the release at the ``after_impacts``-th one."""
        if ball_id != self.first_ball or body != self.body or self.release_time is not None:
            return
        self.impacts_seen += 1
        if self.impacts_seen >= self.after_impacts and vz_after > 0.0:
            t_apex = t + vz_after / self.gravity
            self.release_time = (
                t_apex + (self.phase_difference % 1.0) * 2.0 * vz_after / self.gravity
            )

    def due(self, t: float) -> bool:
        """True once (the first call at or after the release time)."""
        if self.released or self.release_time is None or t < self.release_time:
            return False
        self.released = True
        return True


__all__ = ['ScheduledRelease']
