"""Experiment 3: horizontal velocity kicks while the ball rises; recovered / total."""

from __future__ import annotations

import argparse
import math

import numpy as np

from juggler_bringup.bag_analysis import kick_outcome, struck_apexes
from juggler_sim.ball_kick import Kick

from .harness import GraphRun, seed_overrides
from .report import SKIP_IMPACTS, cm
from .set_point import DEFAULT_SET_POINT


def exp_kicks(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(args.seed)
    sp = DEFAULT_SET_POINT
    overrides = [*seed_overrides(args.seed), *sp.law_overrides(), *sp.drop_overrides()]
    angles = rng.uniform(-math.pi, math.pi, args.trials)
    # on the rise after ball 0's strikes 10, 10 + spacing, ...: applied by the simulator at
    # its own impacts (juggler_sim.ball_kick), the same in every lockstep run
    kicks = [Kick(0, SKIP_IMPACTS + k * args.spacing,
                  (args.speed * math.cos(a), args.speed * math.sin(a), 0.0))
             for k, a in enumerate(angles)]
    last = kicks[-1].after_impacts + args.spacing + 1
    with GraphRun('kicks', overrides, args.out, respawn_on_drop=True, kicks=kicks) as run:
        run.until(lambda: run.probe.strikes >= last, max_sim=5.0 + 1.5 * last)
        if run.probe.ended:     # respawned MAX_RESPAWNS times: the rest cannot be run
            print(f'[kicks] run ended after {len(run.probe.kick_times)} of {len(kicks)} kicks',
                  flush=True)
        result = run.finish(sp)
    for k, t in zip(kicks, result.probe_kicks):
        print(f'[kicks] kick ({k.delta_velocity[0]:+.3f}, {k.delta_velocity[1]:+.3f}) m/s at '
              f'sim {t:.3f} s, on the rise after strike {k.after_impacts}', flush=True)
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
    if len(outcomes) < len(kicks):   # the run ended first: those trials are not recovered
        print(f'  {len(kicks) - len(outcomes)} kicks never landed (the run ended first)')
    print(f'  recovered {sum(o.recovered for o in outcomes)}/{len(kicks)}; ball respawned '
          f'{run.probe.respawns} times ({run.probe.lost} lost without a floor bounce)')
    args.figures.update({
        'kicks.recovered': f'{sum(o.recovered for o in outcomes)}/{len(kicks)}',
        'kicks.dropped': f'{sum(o.dropped for o in outcomes)}/{len(kicks)}'})
    from juggler_bringup.bag_plots import apex_trace_plot
    path = apex_trace_plot({'kicked run': struck_apexes(ball.apexes)}, sp.xyz,
                           args.out / 'kicks.png', kicks=result.probe_kicks,
                           horizontal_tolerance=args.tolerance,
                           title=f'{args.speed} m/s horizontal kicks while rising')
    print(f'wrote {path}')
    return 0
