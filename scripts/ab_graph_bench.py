"""A/B timing of the one_ball graph: two source trees, alternating runs, medians.

    .venv/bin/python scripts/ab_graph_bench.py OLD_TREE NEW_TREE [REPEATS] [SIM_SECONDS] [SCENARIO]

A tree is a checkout (e.g. ``git worktree add /tmp/old fb2aa28``); its packages go first on
PYTHONPATH, so the installed executables and messages are shared and only the Python code
differs. Runs alternate (old, new, old, ...) so slow drifts of a shared machine hit both alike.
A tree older than 8efd2a6 needs this tree's juggler_bringup/juggler_bringup/graph_bench.py copied
in (the timing itself, ``graph_rtf`` returning a GraphRun).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys

PACKAGES = ['juggler_sim', 'juggler_vision', 'juggler_control', 'juggler_bringup', 'juggler_msgs',
            'juggler_description']
CODE = (
    "import json; from juggler_bringup.graph_bench import graph_rtf; r = graph_rtf({scenario!r}, "
    "{s});"
    "print('RESULT', json.dumps([r.rtf, r.rss_mb, r.cpu_per_sim_s]))"
)


def run(tree: str, seconds: float, scenario: str = 'one_ball'
        ) -> tuple[float, float, dict[str, float]]:
    env = dict(os.environ, PYTHONPATH=':'.join(f'{tree}/{p}' for p in PACKAGES))
    out = subprocess.run([sys.executable, '-c', CODE.format(s=seconds, scenario=scenario)], env=env,
                         capture_output=True, text=True, check=True).stdout
    rtf, rss, cpu = json.loads(next(l for l in out.splitlines() if l.startswith('RESULT'))[7:])
    return rtf, rss, cpu


def main() -> int:
    old, new = sys.argv[1], sys.argv[2]
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    seconds = float(sys.argv[4]) if len(sys.argv) > 4 else 12.0
    scenario = sys.argv[5] if len(sys.argv) > 5 else 'one_ball'
    runs: dict[str, list] = {old: [], new: []}
    for _ in range(repeats):
        for tree in (old, new):
            rtf, rss, cpu = run(tree, seconds, scenario)
            runs[tree].append((rtf, rss, cpu))
            print(f'{tree}: RTF {rtf:.2f}, {rss:.0f} MB, CPU-s per sim-s {sum(cpu.values()):.2f} '
                  + ' '.join(f'{k} {v:.2f}' for k, v in cpu.items()), flush=True)
    for tree, rs in runs.items():
        names = rs[0][2]
        print(f'{tree}: median RTF {statistics.median(r[0] for r in rs):.2f}, '
              f'{statistics.median(r[1] for r in rs):.0f} MB, CPU-s per sim-s '
              f'{statistics.median(sum(r[2].values()) for r in rs):.2f} ('
              + ', '.join(f'{k} {statistics.median(r[2][k] for r in rs):.2f}' for k in names) + ')')
    return 0


if __name__ == '__main__':
    sys.exit(main())
