"""How old a camera frame is when it reaches a point of the chain (no ROS).

In real time every message of the vision and control chain carries the exposure stamp of the
frame it comes from (images and measurements in their header, ball states as
``last_measurement``, references and torque commands as ``source_exposure``). Each node reads
the wall clock where a frame first reaches it and where its output for that frame leaves, so
``/diagnostics`` shows where the exposure-to-torque latency accumulates, hop by hop. The torque
controller's count is the latency itself: the command's stamp (its control tick) minus the
exposure of the first command computed from a frame.
"""

from __future__ import annotations

from collections import deque

import numpy as np


class FrameAge:
    """The ages of the newest ``keep`` frames at one point; ``summary()`` for /diagnostics.

    A frame counts once, when it first shows up (``at`` with an exposure newer than every one
    seen); 0 (no frame) and older frames are ignored.
    """

    def __init__(self, keep: int = 6000) -> None:
        self._ms: deque[float] = deque(maxlen=keep)
        self._newest_exposure = 0

    def is_new(self, exposure_ns: int) -> bool:
        """Whether ``at`` would count this frame (read the clock only then)."""
        return exposure_ns > self._newest_exposure

    def at(self, now_ns: int, exposure_ns: int) -> None:
        """The frame exposed at ``exposure_ns`` is here at ``now_ns`` (both ns)."""
        if exposure_ns <= self._newest_exposure:   # 0 (no frame), or a frame already counted
            return
        self._newest_exposure = exposure_ns
        self._ms.append((now_ns - exposure_ns) * 1e-6)

    def summary(self) -> str:
        """'p50 P99 max N' in ms over the frames kept (empty before the first frame)."""
        if not self._ms:
            return ''
        ms = np.fromiter(self._ms, float)
        return (f'p50 {np.percentile(ms, 50):.2f} p99 {np.percentile(ms, 99):.2f} '
                f'max {ms.max():.2f} n {len(ms)}')
