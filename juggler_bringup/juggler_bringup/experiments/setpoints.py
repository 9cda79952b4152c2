"""Experiment 2: apex errors over set points, and a set-point change while juggling."""

from __future__ import annotations

import argparse
from typing import Iterable

from juggler_bringup.bag_analysis import (
    Apex,
    apex_errors,
    apex_stats,
    flights_after,
    settling_index,
    struck_apexes,
)

from .harness import GraphRun, juggle_run, seed_overrides
from .report import SKIP_IMPACTS, STATS_HEADER, cm, ordinal, stats_line
from .set_point import DEFAULT_SET_POINT, SetPoint

SETPOINT_TABLE = [
    SetPoint(0.00, 0.45, 0.07 + 0.30), SetPoint(0.00, 0.45, 0.07 + 0.80),
    SetPoint(0.30, 0.32, 0.07 + 0.45), SetPoint(-0.38, 0.12, 0.07 + 0.60),
    SetPoint(0.20, -0.45, 0.07 + 0.70), SetPoint(-0.25, -0.30, 0.07 + 0.40),
]


def exp_setpoints(args: argparse.Namespace) -> int:
    table = SETPOINT_TABLE[:args.count]
    results: dict[str, tuple[tuple[float, float, float], list[Apex]]] = {}
    lines = []
    stats, drops = [], 0
    for k, sp in enumerate(table):
        result = juggle_run(f'setpoint_{k}', sp, args.out, args.seed, args.impacts,
                            reuse=args.reuse)
        lines.append(stats_line(result, sp))
        stats.append(apex_stats(result.ball.apexes if result.ball else [], sp.xyz,
                                skip=SKIP_IMPACTS))
        drops += result.ball.drops if result.ball else 0
        results[sp.label()] = (sp.xyz, struck_apexes(result.ball.apexes) if result.ball else [])
        print(STATS_HEADER + '\n' + lines[-1], flush=True)
    print(f'\nset points, {args.impacts} impacts each, errors after the first {SKIP_IMPACTS}:')
    print(STATS_HEADER)
    print('\n'.join(lines))
    args.figures.update({
        'setpoints.height_rms_cm': _span(s.height_rms_error for s in stats),
        'setpoints.horizontal_rms_cm': _span(s.horizontal_rms_error for s in stats),
        'setpoints.drops': str(drops)})
    from juggler_bringup.bag_plots import setpoint_runs_plot
    print(f'wrote {setpoint_runs_plot(results, SKIP_IMPACTS, args.out / "setpoints.png")}')
    return setpoint_change(args)


def _span(errors: Iterable[float | None]) -> str:
    """``lo-hi`` of the errors in cm ('-' without any)."""
    values = [e for e in errors if e is not None]
    return f'{min(values) * 100:.2f}-{max(values) * 100:.2f}' if values else '-'


def set_point_parameters(sp: SetPoint) -> dict[str, object]:
    return {'apex_height': sp.z, 'apex_position': [sp.x, sp.y]}


def setpoint_change(args: argparse.Namespace) -> int:
    """Juggle at the default set point, change it at ``--change-at`` s sim, watch it converge."""
    old = DEFAULT_SET_POINT
    new = SetPoint(old.x + 0.05, old.y, 0.75)
    overrides = [*seed_overrides(args.seed), *old.law_overrides(), *old.drop_overrides()]
    with GraphRun('setpoint_change', overrides, args.out) as run:
        run.until(lambda: run.monitor.node.sim_time >= args.change_at or run.probe.drops > 0)
        answer = run.probe.set_parameters(set_point_parameters(new))
        t_change = run.monitor.node.sim_time
        print(f'[setpoint_change] at sim {t_change:.2f} s: {old.label()} -> {new.label()}: '
              f'{answer}', flush=True)
        strikes0 = run.probe.strikes
        run.until(lambda: run.probe.strikes >= strikes0 + args.after or run.probe.drops > 0,
                  max_sim=t_change + 2.0 * args.after)
        result = run.finish(new)
    ball = result.ball
    after = flights_after(ball.apexes, ball.impacts, t_change)
    height, horizontal = apex_errors(after, new.xyz)
    tol_z, tol_xy = 0.02, 0.02
    k_z, k_xy = settling_index(height, tol_z), settling_index(horizontal, tol_xy)
    print(f'\nset-point change at {t_change:.2f} s: apex ({old.x:+.2f}, {old.y:+.2f}, '
          f'{old.z:.2f}) -> ({new.x:+.2f}, {new.y:+.2f}, {new.z:.2f}) m; {len(after)} flights '
          f'after it, drops {ball.drops}')
    print('  flight  height error cm  horizontal error cm')
    for k, (dz, dxy) in enumerate(zip(height, horizontal)):
        print(f'  {k + 1:6d}  {dz * 100:15.2f}  {dxy * 100:19.2f}')
    print(f'  height within {tol_z * 100:.0f} cm from flight {ordinal(k_z)}, horizontal within '
          f'{tol_xy * 100:.0f} cm from flight {ordinal(k_xy)} after the change')
    tail = apex_stats(after, new.xyz, skip=max(len(after) - SKIP_IMPACTS, 0))
    print(f'  last {tail.flights} flights: height RMS error {cm(tail.height_rms_error).strip()} '
          f'cm, horizontal RMS error {cm(tail.horizontal_rms_error).strip()} cm')
    args.figures.update({'setpoint_change.height_within_2cm_from_flight': ordinal(k_z),
                         'setpoint_change.horizontal_within_2cm_from_flight': ordinal(k_xy)})
    from juggler_bringup.bag_plots import setpoint_change_plot
    path = setpoint_change_plot(struck_apexes(ball.apexes), t_change, old.xyz, new.xyz,
                                args.out / 'setpoint_change.png')
    print(f'wrote {path}')
    return 0



