"""Exposure-to-torque latency of a real-time bag per window of exposures (default 20 s).

    .venv/bin/python scripts/latency_windows.py BAG_DIR [WINDOW_S]

The analyzer's definition (juggler_bringup.bag_analysis.realtime.latency_stats): a frame's
latency is the stamp of the first torque command whose ``source_exposure`` is that frame, minus
the exposure. Shows how a run's p50 moves with the machine's spells, and the share of frames at
or under 8 ms (the issue-11 goal), which a p50 counted in 2 ms control ticks hides.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader


def first_commands(bag: Path) -> dict[int, int]:
    """Exposure stamp -> the stamp of the first torque command computed from it (ns)."""
    first: dict[int, int] = {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/joint_torque_cmd']
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            exposure = msg.source_exposure.sec * 10**9 + msg.source_exposure.nanosec
            if exposure > 0 and (exposure not in first or stamp < first[exposure]):
                first[exposure] = stamp
    return first


def main() -> int:
    bag = Path(sys.argv[1])
    window = float(sys.argv[2]) if len(sys.argv) > 2 else 20.0
    first = first_commands(bag)
    if not first:
        print(f'{bag}: no torque command carries a source exposure', file=sys.stderr)
        return 1
    exposures = np.array(sorted(first))
    ms = np.array([(first[e] - e) * 1e-6 for e in exposures])
    t = (exposures - exposures[0]) * 1e-9
    for start in np.arange(0.0, t[-1] + 1e-9, window):
        sel = (t >= start) & (t < start + window)
        if sel.any():
            p50, p99 = np.percentile(ms[sel], [50, 99])
            print(f'{start:6.0f}-{start + window:<6.0f} s: {sel.sum():5d} frames, p50 '
                  f'{p50:5.1f} ms, p99 {p99:5.1f} ms, <= 8 ms: {np.mean(ms[sel] <= 8.0):.2f}')
    print(f'all: {len(ms)} frames, p50 {np.percentile(ms, 50):.1f} ms, <= 8 ms: '
          f'{np.mean(ms <= 8.0):.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
