"""Exposure-to-torque latency as the controller sees it (no ROS).

Each torque command carries the exposure stamp of the frame behind its reference. The first
command with a new exposure stamp is the first torque computed from that frame; its latency is
the command's stamp (its control tick) minus the exposure. Counted in the controller itself, so
the figure does not depend on a recorder keeping up with 500 commands a second.
"""

from __future__ import annotations

from collections import deque

import numpy as np


class FrameLatency:
    """The latencies of the newest ``keep`` frames; ``summary()`` for /diagnostics."""

    def __init__(self, keep: int = 6000) -> None:
        self._ms: deque[float] = deque(maxlen=keep)
        self._newest_exposure = 0

    def command(self, stamp_ns: int, exposure_ns: int) -> None:
        if exposure_ns <= self._newest_exposure:   # 0 (no frame), or a frame already counted
            return
        self._newest_exposure = exposure_ns
        self._ms.append((stamp_ns - exposure_ns) * 1e-6)

    def summary(self) -> str:
        """'p50 P99 max N' in ms over the frames kept (empty before the first frame)."""
        if not self._ms:
            return ''
        ms = np.fromiter(self._ms, float)
        return (f'p50 {np.percentile(ms, 50):.2f} p99 {np.percentile(ms, 99):.2f} '
                f'max {ms.max():.2f} n {len(ms)}')
