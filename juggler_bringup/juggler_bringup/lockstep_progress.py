"""Patience for a lockstep run, measured from its last progress rather than from its start.

In lockstep a run's sim time advances only as fast as its slowest process gets CPU: on a 2-core
machine shared with others a run that takes 40 s idle takes 10 minutes at a load of 70, and a
wall-clock deadline fixed at the start (``juggler calibrate arm --live`` had 30 s + 60 x the
excitation) fails a run that is slow but fine. What a lockstep run can promise is progress, so
the watchdog here waits as long as sim time keeps advancing and gives up only when it has not
advanced for ``stall_s`` wall seconds (``start_s`` before the first sample: processes starting
and DDS discovery, which take wall time, not sim time). A driver that is gone (its process
exited, :class:`DriverDied`) or silent (alive but publishing nothing, :class:`DriverStalled`)
gives a named error with the sim time it reached.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

#: wall seconds without new sim time after which a started run counts as stalled (the
#: experiments' harness uses the same figure, ``experiments.harness.STALL_S``)
STALL_S = 90.0
#: wall seconds to the first sample: starting the processes and discovery
START_S = 300.0
#: wall seconds between progress lines
REPORT_S = 15.0


class DriverStalled(RuntimeError):
    """No new sim time for too long: the driver (or a node the lockstep chain waits for) is
    alive but silent. ``sim_time`` is the last sim time seen, None if none ever came."""

    def __init__(self, message: str, sim_time: float | None) -> None:
        super().__init__(message)
        self.sim_time = sim_time


class DriverDied(RuntimeError):
    """A process of the run exited before the run was done."""


@dataclass
class ProgressWatchdog:
    """Feed it the newest sim time (None while there is none) as often as you like."""

    what: str
    #: sim time (s) at which the run is done (for the progress line's percentage)
    end: float
    start_s: float = START_S
    stall_s: float = STALL_S
    report_s: float = REPORT_S
    clock: Callable[[], float] = time.monotonic
    _t0: float = field(init=False)
    _first: tuple[float, float] | None = field(init=False, default=None)   # (wall, sim)
    _last: tuple[float, float] | None = field(init=False, default=None)
    _reported: float = field(init=False)

    def __post_init__(self) -> None:
        if self.start_s <= 0 or self.stall_s <= 0:
            raise ValueError(f'timeouts must be positive (start {self.start_s}, stall '
                             f'{self.stall_s})')
        self._t0 = self._reported = self.clock()

    @property
    def sim_time(self) -> float | None:
        return None if self._last is None else self._last[1]

    def update(self, sim_time: float | None) -> str | None:
        """Record ``sim_time``; raise :class:`DriverStalled` if it has not advanced for too
        long; return a progress line every ``report_s`` (else None)."""
        now = self.clock()
        if sim_time is not None and (self._last is None or sim_time > self._last[1]):
            self._last = (now, sim_time)
            if self._first is None:
                self._first = self._last
        if self._last is None:
            if now - self._t0 > self.start_s:
                raise DriverStalled(
                    f'{self.what}: no sample in {self.start_s:.0f} s wall since the start (did '
                    f'every process start? is the driver on this ROS_DOMAIN_ID?)', None)
        elif now - self._last[0] > self.stall_s:
            raise DriverStalled(
                f'{self.what}: sim time stuck at {self._last[1]:.3f} s of {self.end:.3f} s for '
                f'{now - self._last[0]:.0f} s wall (it had advanced {self.rate():.3g} sim-s per '
                f'wall-s): the driver or a node it waits for stopped', self._last[1])
        if now - self._reported >= self.report_s:
            self._reported = now
            return self.progress()
        return None

    def rate(self) -> float:
        """Sim seconds per wall second since the first sample (0 before two)."""
        if self._first is None or self._last is None or self._last[0] <= self._first[0]:
            return 0.0
        return (self._last[1] - self._first[1]) / (self._last[0] - self._first[0])

    def progress(self) -> str:
        wall = self.clock() - self._t0
        if self._last is None:
            return f'{self.what}: waiting for the first sample ({wall:.0f} s wall)'
        sim, rate = self._last[1], self.rate()
        left = f', ~{(self.end - sim) / rate:.0f} s wall left' if rate > 0 else ''
        return (f'{self.what}: sim {sim:.2f} / {self.end:.2f} s '
                f'({100 * min(sim / self.end, 1.0) if self.end > 0 else 100:.0f} %), '
                f'{rate:.3g} sim-s per wall-s, {wall:.0f} s wall{left}')


__all__ = ['REPORT_S', 'START_S', 'STALL_S', 'DriverDied', 'DriverStalled', 'ProgressWatchdog']
