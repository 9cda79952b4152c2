"""When free-running cameras expose: each on its own clock, at one rate, offset from each other.

Camera c exposes frame n >= 1 at n / rate + offset_c (two cameras a few ms apart, as two
unsynchronized real cameras of one model are), taken at the first world instant at or after it
(the physics step: the image shows the world as it is then, and is stamped with that instant).

Frame 0 of every camera is at t = 0, as one start trigger would take it. In lockstep it must be:
the first ball states (and so the command for the second tick) wait for the first stereo pair,
and an image exposed after the first tick needs the world past that tick, i.e. that command
(a pair 0 / 3 ms deadlocked the start at t = 2 ms). From frame 1 on, the previous pair covers
the ticks until the next one is complete (the observer's vision_delay > a frame period + the
offset). No ROS.
"""

from __future__ import annotations


class FreeRunningExposures:
    """Due exposures of cameras with offsets ``offsets_ns`` at ``rate`` frames per second."""

    def __init__(self, rate: float, offsets_ns: tuple[int, ...]) -> None:
        if rate <= 0:
            raise ValueError(f'camera rate must be > 0 Hz, got {rate}')
        if any(o < 0 or o * 1e-9 >= 1.0 / rate for o in offsets_ns):
            raise ValueError(f'camera offsets must be in [0, one frame period {1e9 / rate:.0f} '
                             f'ns), got {offsets_ns}')
        self.rate = rate
        self.offsets_ns = offsets_ns
        self.frame = [0] * len(offsets_ns)   # the next frame index of each camera

    def instant_ns(self, camera: int, frame: int) -> int:
        """Nominal exposure instant of ``camera``'s frame ``frame`` (ns since t = 0)."""
        if frame == 0:
            return 0
        return round(frame * 1e9 / self.rate) + self.offsets_ns[camera]

    def due(self, t_ns: int) -> list[int]:
        """The cameras whose next exposure is at or before ``t_ns`` (each taken once)."""
        cams = []
        for c in range(len(self.offsets_ns)):
            if self.instant_ns(c, self.frame[c]) <= t_ns:
                cams.append(c)
                # a world step longer than a frame period skips frames, as a slow camera would
                while self.instant_ns(c, self.frame[c]) <= t_ns:
                    self.frame[c] += 1
        return cams
