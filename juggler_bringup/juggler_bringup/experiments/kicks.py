"""Experiment 3: horizontal velocity kicks while the ball rises; recovered / total."""

from __future__ import annotations

import argparse
import math

import numpy as np

from juggler_bringup.bag_analysis import kick_outcome, struck_apexes

from .harness import GraphRun, seed_overrides
from .report import SKIP_IMPACTS, cm
from .set_point import DEFAULT_SET_POINT


def exp_kicks(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(args.seed)
    sp = DEFAULT_SET_POINT
    overrides = [*seed_overrides(args.seed), *sp.law_overrides(), *sp.drop_overrides()]
    angles = rng.uniform(-math.pi, math.pi, args.trials)
    with GraphRun('kicks', overrides, args.out, respawn_on_drop=True) as run:
        next_at = SKIP_IMPACTS
        for trial, angle in enumerate(angles):
            run.until(lambda: run.probe.strikes >= next_at)
            dv = (args.speed * math.cos(angle), args.speed * math.sin(angle), 0.0)
            run.probe.arm_kick(dv)
            run.until(lambda: not run.probe.kick_pending)
            if run.probe.ended:     # respawned MAX_RESPAWNS times: the rest cannot be run
                print(f'[kicks] run ended before trial {trial + 1}', flush=True)
                break
            strikes = run.probe.strikes
            print(f'[kicks] trial {trial + 1}: kick ({dv[0]:+.3f}, {dv[1]:+.3f}) m/s at sim '
                  f'{run.probe.kick_times[-1]:.3f} s, after strike {strikes}', flush=True)
            next_at = strikes + args.spacing
        run.until(lambda: run.probe.strikes >= next_at + 1, max_sim=run.monitor.node.sim_time
                  + 2.0 * args.spacing)
        result = run.finish(sp)
    ball = result.ball
    outcomes = [kick_outcome(ball.impacts, ball.apexes, t, sp.xyz, window=args.window,
                             tolerance=args.tolerance) for t in result.probe_kicks]
    print(f'\nkicks: {args.speed} m/s horizontal, random direction (seed {args.seed}), while '
          f'rising; recovered = no drop within {args.window} impacts and the last flight of '
          f'them within {args.tolerance * 100:.0f} cm of the set point horizontally')
    print('  trial  t kick s  peak xy err cm  final xy err cm  flights to <tol  drop  recovered')
    for k, o in enumerate(outcomes):
        print(f'  {k + 1:5d}  {o.t_kick:8.2f}  {cm(o.peak_horizontal_error):>14}  '
              f'{cm(o.final_horizontal_error):>15}  '
              f'{"-" if o.flights_to_recover is None else o.flights_to_recover + 1:>15}  '
              f'{"yes" if o.dropped else "no":>4}  '
              f'{"yes" if o.recovered else ("INCOMPLETE" if not o.complete else "no"):>9}')
    print(f'  recovered {sum(o.recovered for o in outcomes)}/{len(outcomes)}; ball respawned '
          f'{run.probe.respawns} times ({run.probe.lost} lost without a floor bounce)')
    args.figures.update({
        'kicks.recovered': f'{sum(o.recovered for o in outcomes)}/{len(outcomes)}',
        'kicks.dropped': f'{sum(o.dropped for o in outcomes)}/{len(outcomes)}'})
    from juggler_bringup.bag_plots import apex_trace_plot
    path = apex_trace_plot({'kicked run': struck_apexes(ball.apexes)}, sp.xyz,
                           args.out / 'kicks.png', kicks=result.probe_kicks,
                           horizontal_tolerance=args.tolerance,
                           title=f'{args.speed} m/s horizontal kicks while rising')
    print(f'wrote {path}')
    return 0
