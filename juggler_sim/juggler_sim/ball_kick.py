"""Velocity kicks scheduled inside the simulated world (the experimenter's bat). No ROS.

A kick is (ball b, impact n, dv): on ball b's rise after its n-th paddle impact, at the moment its
vertical speed has fallen to the fraction f of the speed vz it left the paddle with, the ball's
velocity jumps by dv (m/s, world frame):

    t_kick = t_impact + (1 - f) vz / g        (vz - g (t_kick - t_impact) = f vz)

f = 1 / sqrt 2 is halfway up the rise in height (v^2 falls linearly with height). The impact is the
simulator's own contact event, so a lockstep run kicks at the same physics step every time,
whatever the load; a kick asked for over a service from outside (``sim/perturb_ball``) lands
whenever the request is taken, which under load is up to seconds of sim time late.

The same schedule fed the published ``/sim/impacts`` (whose stamps are these sim times) gives an
experiment the kick times without a message of their own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from juggler_interfaces.ballistics import GRAVITY

#: numbers per kick in the flat parameter form: ball, after impact n, dv x y z
KICK_FIELDS = 5
#: where on the rise a kick lands by default: halfway up in height
HALFWAY_UP = 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class Kick:
    ball_id: int
    after_impacts: int
    delta_velocity: tuple[float, float, float]


@dataclass
class ScheduledKick:
    kick: Kick
    time: float      # sim s


@dataclass
class KickSchedule:
    kicks: list[Kick]
    rise_fraction: float = HALFWAY_UP
    body: str = 'paddle'
    gravity: float = GRAVITY
    #: kicks whose time is known (their impact came), earliest first, not yet applied
    pending: list[ScheduledKick] = field(default_factory=list)
    #: kicks whose impact came with the ball not rising (vz <= 0): never applied
    skipped: list[Kick] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not 0.0 <= self.rise_fraction < 1.0:
            raise ValueError(f'rise fraction must be in [0, 1), got {self.rise_fraction}')
        for k in self.kicks:
            if k.after_impacts < 1:
                raise ValueError(f'a kick comes after impact n >= 1, got {k.after_impacts}')
        self._impacts: dict[int, int] = {}

    @classmethod
    def from_flat(cls, values: list[float], **kwargs) -> 'KickSchedule':
        """``values``: KICK_FIELDS numbers per kick (ball, after impact n, dv x, dv y, dv z)."""
        if len(values) % KICK_FIELDS:
            raise ValueError(f'a kick schedule needs {KICK_FIELDS} numbers per kick (ball, '
                             f'impact n, dv x y z), got {len(values)}')
        rows = np.asarray(values, float).reshape(-1, KICK_FIELDS)
        kicks = [Kick(int(r[0]), int(r[1]), (float(r[2]), float(r[3]), float(r[4])))
                 for r in rows]
        return cls(kicks, **kwargs)

    def on_impact(self, ball_id: int, body: str, t: float, vz_after: float) -> None:
        """Feed every impact event, in time order; times the kicks that follow this one."""
        if body != self.body:
            return
        n = self._impacts[ball_id] = self._impacts.get(ball_id, 0) + 1
        for k in self.kicks:
            if k.ball_id != ball_id or k.after_impacts != n:
                continue
            if vz_after <= 0.0:
                self.skipped.append(k)
                continue
            t_kick = t + (1.0 - self.rise_fraction) * vz_after / self.gravity
            self.pending.append(ScheduledKick(k, t_kick))
        self.pending.sort(key=lambda s: s.time)

    def next_time(self) -> float | None:
        return self.pending[0].time if self.pending else None

    def due(self, t: float) -> list[ScheduledKick]:
        """The kicks due at or before sim time ``t`` (each returned once)."""
        out = [s for s in self.pending if s.time <= t]
        self.pending = self.pending[len(out):]
        return out


def kick_schedule_values(kicks: list[Kick]) -> list[float]:
    """The flat parameter form of ``kicks`` (``juggler_sim.kick_schedule``)."""
    return [float(v) for k in kicks for v in (k.ball_id, k.after_impacts, *k.delta_velocity)]


__all__ = ['HALFWAY_UP', 'KICK_FIELDS', 'Kick', 'KickSchedule', 'ScheduledKick',
           'kick_schedule_values']
