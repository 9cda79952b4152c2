"""Experiment 4: the kappa1 sweep: apex levels, the Fig. 4 diagram, return maps."""

from __future__ import annotations

import argparse
import math
from typing import Sequence

import numpy as np

from juggler_bringup.bag_analysis import apex_levels, orbit_period, struck_apexes

from .harness import juggle_run
from .set_point import DEFAULT_SET_POINT, SetPoint


def ideal_sweep(values: Sequence[float], set_point: SetPoint, record: int) -> list[np.ndarray]:
    """The ideal-paddle core's apex heights (the closed loop (11) with perfect tracking)."""
    from juggler_bringup.harness.ideal_paddle_sim import apex_height_sweep
    from juggler_control.mirror_law import MirrorLaw
    law = MirrorLaw(apex_height=set_point.z, apex_position=(set_point.x, set_point.y))
    return apex_height_sweep(law, 'kappa1', np.asarray(values, float), transient=200,
                             record=record)


def exp_bifurcation(args: argparse.Namespace) -> int:
    sp = DEFAULT_SET_POINT
    values = list(args.values)
    measured: dict[float, list[float]] = {}
    maps: dict[float, list[tuple[float, float]]] = {}
    for value in values:
        result = juggle_run(f'kappa1_{value:.3f}', sp, args.out, args.seed, args.impacts,
                            extra=[f'mirror_law.kappa1={value}'], reuse=args.reuse)
        apexes = struck_apexes(result.ball.apexes) if result.ball else []
        measured[value] = [a.position[2] for a in apexes[-args.last:]]
        maps[value] = result.ball.return_map if result.ball else []
        print(f'[bifurcation] kappa1 {value:.3f}: {len(apexes)} flights, last: '
              + ', '.join(f'{h:.3f}' for h in measured[value]), flush=True)
    print('\nideal-paddle core (ideal_paddle_sim.apex_height_sweep) ...', flush=True)
    ideal_at = ideal_sweep(values, sp, args.last)
    fine = np.linspace(min(values), max(values), 29)
    ideal_fine = ideal_sweep(fine, sp, 16)
    print(f'\nbifurcation over kappa1 (apex set point {sp.z} m): last {args.last} flights of '
          f'{args.impacts} impacts; levels = clusters split at gaps > {args.level_gap * 100:.1f} '
          f'cm (aperiodic) or the phase means of a period-p orbit; period = smallest p with '
          f'RMS(apex k+p - apex k) <= {args.period_tol * 100:.0f} cm')
    print('  kappa1  flights  period  lag-1/lag-2 RMS cm  levels  apex levels m (graph)'
          '        ideal core: period, levels m')
    periods = []
    for value, ideal in zip(values, ideal_at):
        h = np.asarray(measured[value])
        period, levels = apex_levels(h, args.period_tol, args.level_gap)
        periods.append(f'{value:g}: {_period_text(period)}')
        lags = [float(np.sqrt(np.mean((h[p:] - h[:-p]) ** 2))) if h.size > p else math.nan
                for p in (1, 2)]
        core_period, core = apex_levels(ideal, 1e-3, 2e-3)
        core_text = (f'{_period_text(core_period)}, '
                     + ', '.join(f'{c:.3f}' for c in core[:4]) + (' ...' if len(core) > 4 else '')
                     if len(ideal) else 'ball lost')
        level_text = ', '.join(f'{x:.3f}' for x in levels[:4]) + (' ...' if len(levels) > 4 else '')
        print(f'  {value:6.3f}  {h.size:7d}  {_period_text(period):>6}  '
              f'{lags[0] * 100:8.2f} / {lags[1] * 100:5.2f}  {len(levels):6d}  '
              f'{level_text:<27}  {core_text}')
    args.figures['bifurcation.period_by_kappa1'] = ', '.join(periods)
    from juggler_bringup.bag_plots import bifurcation_plot, return_maps_plot
    path = bifurcation_plot(measured, dict(zip(fine, ideal_fine)), sp.z,
                            args.out / 'bifurcation.png')
    print(f'wrote {path}')
    chosen = _return_map_values(values, measured, args.period_tol)
    if chosen:
        path = return_maps_plot({f'kappa1 = {v:.3f}': maps[v] for v in chosen}, sp.z,
                                args.out / 'return_maps.png')
        print(f'wrote {path}')
    return 0


def _period_text(period: int | None) -> str:
    return 'none' if period is None else str(period)


def _return_map_values(values: Sequence[float], measured: dict[float, list[float]],
                       tolerance: float) -> list[float]:
    """The largest period-one value and the first period-two value (those that exist)."""
    periods = {v: orbit_period(measured[v], tolerance) for v in values if measured[v]}
    one = [v for v, p in periods.items() if p == 1]
    two = [v for v, p in periods.items() if p == 2]
    return ([max(one)] if one else []) + ([min(two)] if two else [])
