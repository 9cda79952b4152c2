"""Speed of the two-ball graph against the one-ball graph, side by side (issue 16, item 9).

    .venv/bin/python scripts/two_ball_speed.py [REPEATS] [SIM_SECONDS]

Alternating runs (one_ball, two_ball, one_ball, ...) of juggler_bringup.graph_bench.graph_rtf,
lockstep, one process per node; the two-ball run releases its second ball after ball 0's first
impact (~0.7 s), so two balls are juggled over (nearly) the whole timed span (after sim second 1).
Prints medians of the real-time factor and of the summed CPU seconds per sim second.
"""

from __future__ import annotations

import statistics
import sys

from juggler_bringup.graph_bench import graph_rtf

TWO_BALL = ['juggler_sim.release_after_impacts=1', 'juggler_sim.release_phase=0.5']


def main() -> int:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
    runs: dict[str, list] = {'one_ball': [], 'two_ball': []}
    for _ in range(repeats):
        for name in runs:
            r = graph_rtf(name, seconds, TWO_BALL if name == 'two_ball' else None)
            runs[name].append(r)
            print(
                f"{name}: real-time factor {r.rtf:.3f}, CPU {sum(r.cpu_per_sim_s.values()):.2f} s "
                f"per sim s",
                flush=True,
            )
    med = {
        n: (
            statistics.median(r.rtf for r in rs),
            statistics.median(sum(r.cpu_per_sim_s.values()) for r in rs),
        )
        for n, rs in runs.items()
    }
    for n, (rtf, cpu) in med.items():
        print(f'{n}: median real-time factor {rtf:.3f}, CPU {cpu:.2f} s per sim s ({repeats} runs)')
    print(f'two_ball / one_ball: real-time factor x{med["two_ball"][0] / med["one_ball"][0]:.2f}, '
          f'CPU per sim s x{med["two_ball"][1] / med["one_ball"][1]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
