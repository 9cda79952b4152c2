"""When did `juggler experiment kicks` kick? The probe asks for each kick from /sim/ball_truth
(at half the rise) and its log prints that time; the kick itself is the first jump of the ball's
horizontal velocity in the bag's truth after it. Prints, per trial, the delay and how long after
the last paddle impact the kick landed.

    python scripts/kick_timing.py runs/experiments/kicks/bags/kicks kicks.log
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np

from juggler_bringup.bag_analysis.reading import read_bag

#: a kick changes the horizontal velocity by >= 0.2 m/s in one tick; flight alone by 0
JUMP = 0.15


def main(bag: str, log: str) -> int:
    contents = read_bag(Path(bag))
    truth = contents.truth[0]
    t, v = np.array(truth.t), np.array(truth.v)
    jump = np.linalg.norm(np.diff(v[:, :2], axis=0), axis=1) > JUMP
    jumps = t[1:][jump]
    impacts = np.array([i.t for i in contents.impacts if i.ball_id == 0 and i.body == 'paddle'])
    for line in Path(log).read_text().splitlines():
        m = re.search(r'trial (\d+): kick .* at sim ([\d.]+) s', line)
        if not m:
            continue
        asked = float(m.group(2))
        after = jumps[jumps >= asked - 1e-9]
        if not len(after):
            print(f'trial {m.group(1)}: asked at {asked:.3f} s, never applied')
            continue
        done = after[0]
        before = impacts[impacts <= done]
        since = done - before.max() if len(before) else float('nan')
        print(f'trial {m.group(1)}: asked at {asked:.3f} s, applied at {done:.3f} s '
              f'(+{done - asked:.3f} s), {since:.3f} s after the paddle impact before it')
    return 0


if __name__ == '__main__':
    raise SystemExit(main(*sys.argv[1:3]))
