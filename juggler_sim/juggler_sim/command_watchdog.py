"""The driver's command timeout in real time, and the stops it makes, measured (no ROS).

A hardware driver applies the newest torque command at each cycle until it is older than
``command_timeout``; from then on it applies zero torque (a *stop*) until a fresh command comes
(a *resume*). Older means: the tick's instant minus the command's stamp (the joint-state time
the command was computed for) exceeds the timeout, so the stop lands on the first tick more than
``command_timeout`` after the command's stamp, whatever the load.

Each stop is measured from the driver's side in two clocks:

- ``command_age``: tick instant - command stamp, on the tick grid (the criterion itself:
  at most ``command_timeout`` + one control period, by construction);
- ``since_taken``: the wall-clock instant the driver's cycle decided the zero torque minus the
  instant the same driver took (received) that last command. This is what an observer of the
  amplifier would time; it includes the driver's own lateness when its cycle runs late.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ['CommandWatchdog', 'Stop']


@dataclass
class Stop:
    """One interval of zero torque after the commands went stale."""

    tick_ns: int             # instant of the first zero-torque tick (the tick grid)
    command_stamp_ns: int    # stamp of the newest command at that tick
    taken_wall_ns: int       # wall clock when the driver took that command
    applied_wall_ns: int     # wall clock when the driver's cycle decided the zero torque
    resumed_tick_ns: int | None = None    # first tick with a fresh command again
    resumed_wall_ns: int | None = None

    @property
    def command_age_s(self) -> float:
        return (self.tick_ns - self.command_stamp_ns) * 1e-9

    @property
    def since_taken_s(self) -> float:
        return (self.applied_wall_ns - self.taken_wall_ns) * 1e-9

    @property
    def duration_s(self) -> float | None:
        """Zero torque from the stop to the resume, on the tick grid (None: still stopped)."""
        if self.resumed_tick_ns is None:
            return None
        return (self.resumed_tick_ns - self.tick_ns) * 1e-9


class CommandWatchdog:
    """The newest command, the torque of each tick (it or zero), and the stops.

    Args:
        timeout_ns: ``command_timeout`` (ns).
        n_joints: torque vector length (zero torque).
    """

    def __init__(self, timeout_ns: int, n_joints: int) -> None:
        if timeout_ns <= 0:
            raise ValueError(f'command_timeout must be > 0, got {timeout_ns * 1e-9} s')
        self.timeout_ns = timeout_ns
        self._zero = np.zeros(n_joints)
        self.newest: tuple[int, np.ndarray, int] | None = None   # stamp, torque, taken wall
        self.stops: list[Stop] = []
        self.stopped = False

    def take(self, stamp_ns: int, tau: np.ndarray, wall_ns: int) -> None:
        """A command received (taken) by the driver at wall instant ``wall_ns``: the newest wins."""
        self.newest = (stamp_ns, tau, wall_ns)

    def fresh(self, tick_ns: int) -> bool:
        return self.newest is not None and tick_ns - self.newest[0] <= self.timeout_ns

    def torque(self, tick_ns: int, wall_ns: int) -> np.ndarray:
        """The torque for the period starting at tick instant ``tick_ns``, decided at
        ``wall_ns``: the newest command if fresh, else zero (a stop starts or goes on)."""
        if self.fresh(tick_ns):
            if self.stopped:
                self.stopped = False
                self.stops[-1].resumed_tick_ns, self.stops[-1].resumed_wall_ns = tick_ns, wall_ns
            return self.newest[1]
        if not self.stopped and self.newest is not None:   # never commanded: no stop to time
            self.stopped = True
            stamp, _, taken = self.newest
            self.stops.append(Stop(tick_ns, stamp, taken, wall_ns))
        return self._zero

    @property
    def last_stop(self) -> Stop | None:
        return self.stops[-1] if self.stops else None
