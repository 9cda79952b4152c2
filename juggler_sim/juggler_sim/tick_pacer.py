"""Real-time pacing of the simulator's control ticks, as a hardware driver's cycle (no ROS).

Tick k is *for* the instant ``start + k * period`` of the wall clock: its joint state is the state
at that instant and is stamped with it. The driver wakes up (a timer) and serves the newest tick
whose instant has come. When it wakes more than one period late, the ticks in between are
*missed cycles*: the physics still runs through them (the world does not wait), with the
command that was valid for each, but their states are never published and nothing waits for
them. On hardware the same happens when a driver's cycle overruns.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class TickPacer:
    """Which tick is due at a monotonic instant, and how many were skipped to get there.

    Args:
        period_ns: control period (ns).
        start_ns: monotonic instant of tick 0 (ns).
    """

    period_ns: int
    start_ns: int
    served: int = 0          # the newest tick served (tick 0 is served at the start)

    def __post_init__(self) -> None:
        if self.period_ns <= 0:
            raise ValueError(f'period_ns must be > 0, got {self.period_ns}')

    def due(self, now_ns: int) -> int:
        """Index of the newest tick whose instant is at or before ``now_ns``."""
        return max(0, (now_ns - self.start_ns) // self.period_ns)

    def serve(self, now_ns: int) -> tuple[int, int]:
        """Serve the tick due at ``now_ns``: returns (ticks to step through, missed cycles).

        ``(0, 0)``: woke before the next tick's instant, nothing to do. ``(n, n - 1)``: n ticks
        of physics to run, of which the last is published and ``n - 1`` were missed.
        """
        due = self.due(now_ns)
        if due <= self.served:
            return 0, 0
        n = due - self.served
        self.served = due
        return n, n - 1

    def lateness_ns(self, now_ns: int) -> int:
        """How long after the served tick's instant ``now_ns`` is (>= 0 when serving it)."""
        return now_ns - (self.start_ns + self.served * self.period_ns)
