"""The one-ball apex bias (issue 16, item 7): set points x seeds x trim gains through the graph.

    python scripts/apex_bias.py --seconds 60 --seeds 5 11 --gains 0 0.25 \\
        --set-points 0,0.45,0.62 0.25,-0.35,0.70 -0.38,0.15,0.55

Per run, over the flights after the first 10 strikes (ground truth from the bag): apex height
and horizontal RMS error, the mean error (the bias: height, radial -- positive = further from
joint 1 than the set point -- and tangential) and its spread; and what the paddle impacts were
(the causes): the effective restitution -(v+ - v_p).n / (v- - v_p).n, the contact normal's tilt
along the radius (mrad, positive = tilted outwards), the height of contact vs the level paddle's.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from juggler_bringup.experiments.harness import juggle_run
from juggler_bringup.experiments.set_point import IMPACT_PLANE_Z, SetPoint
from juggler_bringup.scoring import struck_apexes

SKIP = 10


def _impact_causes(impacts, sp: SetPoint) -> str:
    paddle = [i for i in impacts if i.body == 'paddle'][SKIP:]
    if not paddle:
        return 'no impacts'
    e, tilt, dz, up = [], [], [], []
    for i in paddle:
        n, vp = np.array(i.normal), np.array(i.body_velocity)
        rel_b, rel_a = np.array(i.velocity_before) - vp, np.array(i.velocity_after) - vp
        e.append(-(rel_a @ n) / (rel_b @ n))
        r = np.array([i.position[0], i.position[1], 0.0])
        tilt.append(1e3 * float(n @ (r / np.linalg.norm(r))))
        dz.append(1e3 * (i.position[2] + 0.02 - IMPACT_PLANE_Z))   # contact z + r vs centre z
        up.append(vp[2] / -i.velocity_before[2])
    def ms(x):
        return f'{np.mean(x):+.4f} sd {np.std(x):.4f}'
    return (f'{len(paddle)} impacts: effective restitution {ms(e)}; radial normal tilt '
            f'{ms(tilt)} mrad; contact height {ms(dz)} mm off the level paddle; paddle '
            f'upward speed / ball speed {ms(up)}')


def summarize(label: str, sp: SetPoint, ball) -> str:
    """One run's apex bias and spread after the first SKIP strikes, and its impacts."""
    kept = struck_apexes(ball.apexes)[SKIP:]
    p = np.array([a.position for a in kept]) - np.array(sp.xyz)
    radial = np.array([sp.x, sp.y]) / math.hypot(sp.x, sp.y)
    tangential = np.array([-radial[1], radial[0]])
    d_r, d_t = p[:, :2] @ radial, p[:, :2] @ tangential
    return (f'{label}: {ball.strikes} strikes, {ball.drops} drops, {len(kept)} flights; apex '
            f'height RMS {1e3 * np.sqrt(np.mean(p[:, 2] ** 2)):.2f} mm (mean '
            f'{1e3 * p[:, 2].mean():+.2f}, sd {1e3 * p[:, 2].std():.2f}), horizontal RMS '
            f'{1e3 * np.sqrt(np.mean(np.sum(p[:, :2] ** 2, 1))):.2f} mm (radial mean '
            f'{1e3 * d_r.mean():+.2f} sd {1e3 * d_r.std():.2f}, tangential mean '
            f'{1e3 * d_t.mean():+.2f} sd {1e3 * d_t.std():.2f})'
            f'\n    {_impact_causes(ball.impacts, sp)}')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seconds', type=float, default=60.0)
    ap.add_argument('--seeds', type=int, nargs='+', default=[5])
    ap.add_argument('--gains', type=float, nargs='+', default=[0.0, 0.25])
    ap.add_argument('--set-points', nargs='+', default=['0,0.45,0.62'])
    ap.add_argument('--out', type=Path, default=Path('runs/apex_bias'))
    ap.add_argument('--reuse', action='store_true', help='analyse bags an earlier run left')
    ap.add_argument('--bag', type=Path, help='only analyse this one-ball bag (first set point)')
    args = ap.parse_args()
    if args.bag:
        from juggler_bringup.bag_analysis import analyze_bag
        sp = SetPoint(*(float(v) for v in args.set_points[0].split(',')))
        print(summarize(str(args.bag), sp, analyze_bag(args.bag, apex_set_point=sp.xyz).balls[0]))
        return 0
    rows = []
    for text in args.set_points:
        sp = SetPoint(*(float(v) for v in text.split(',')))
        for seed in args.seeds:
            for gain in args.gains:
                name = f'sp{sp.x:+.2f}_{sp.y:+.2f}_{sp.z:.2f}_s{seed}_k{gain:g}'
                result = juggle_run(name, sp, args.out, seed, 10 ** 6, max_sim=args.seconds,
                                    extra=[f'mirror_law.apex_trim_gain={gain}'],
                                    reuse=args.reuse)
                line = summarize(f'{sp.label()} seed {seed} trim {gain:g}', sp, result.ball)
                print(line, flush=True)
                rows.append(line)
    print('\n' + '\n'.join(rows))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
