"""Experiment 1: one long juggle from a drop at a random point of the annulus."""

from __future__ import annotations

import argparse

import numpy as np

from juggler_bringup.bag_analysis import apex_stats, struck_apexes

from .harness import juggle_run
from .report import SKIP_IMPACTS, cm
from .set_point import ANNULUS, SetPoint, random_annulus_point


def exp_juggle(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(args.seed)
    x, y = random_annulus_point(rng)
    sp = SetPoint(x, y, args.apex_height)
    print(f'juggle: drop at rest from the apex set point ({x:+.3f}, {y:+.3f}, {sp.z:.3f}) m '
          f'(uniform over the annulus r = {ANNULUS[0]}..{ANNULUS[1]} m, seed {args.seed}); '
          f'first flight vertical; a dropped ball is dropped again; until {args.impacts} '
          f'paddle impacts')
    max_wall = args.max_wall * 60 if args.max_wall else None
    result = juggle_run('juggle', sp, args.out, args.seed, args.impacts, stop_on_drop=False,
                        max_sim=5.0 + 2.0 * args.impacts, max_wall=max_wall)
    ball = result.ball
    stats = apex_stats(ball.apexes, sp.xyz, skip=SKIP_IMPACTS)
    print(f'\njuggle results ({result.bag}):')
    print(f'  paddle impacts {ball.strikes} (asked {args.impacts}), drops '
          f'{ball.drops}, longest run without a drop {ball.longest_run}')
    print(f'  apex after the first {SKIP_IMPACTS} impacts ({stats.flights} flights): height '
          f'mean {stats.height_mean:.4f} m (set point {sp.z:.3f}), RMS error '
          f'{cm(stats.height_rms_error).strip()} cm; horizontal RMS error '
          f'{cm(stats.horizontal_rms_error).strip()} cm')
    print(f'  took {result.sim_time:.1f} s sim, {result.wall_time / 60:.1f} min wall '
          f'(real-time factor {result.sim_time / result.wall_time:.2f}; '
          f'{ball.strikes / result.wall_time * 60:.1f} impacts per wall minute)')
    args.figures.update({
        'juggle.impacts': str(ball.strikes), 'juggle.drops': str(ball.drops),
        'juggle.apex_height_rms_cm': cm(stats.height_rms_error).strip(),
        'juggle.apex_horizontal_rms_cm': cm(stats.horizontal_rms_error).strip()})
    from juggler_bringup.bag_plots import apex_trace_plot
    path = apex_trace_plot({'juggle': struck_apexes(ball.apexes)}, sp.xyz,
                           args.out / 'juggle_apexes.png',
                           title=f'{ball.strikes} paddle impacts, set point {sp.label()} m')
    print(f'wrote {path}')
    return 0
