"""Experiment 5: observer errors, then the same run with dropped frames: is the track kept?"""

from __future__ import annotations

import argparse

import numpy as np

from .harness import RunResult, juggle_run
from .set_point import DEFAULT_SET_POINT


def exp_observer(args: argparse.Namespace) -> int:
    sp = DEFAULT_SET_POINT
    clean = juggle_run('observer', sp, args.out, args.seed, 10 ** 6, max_sim=args.duration,
                       extra=args.param)
    _print_observer('observer, no dropped frames', clean)
    lossy_param = f'stereo_camera.drop_probability={args.drop_probability}'
    lossy = juggle_run('observer_drops', sp, args.out, args.seed, 10 ** 6, max_sim=args.duration,
                       extra=[*args.param, lossy_param])
    _print_observer(f'observer, drop_probability {args.drop_probability}', lossy)
    args.figures.update(_figures('observer', clean))
    args.figures.update(_figures('observer_drops', lossy))
    from juggler_bringup.bag_plots import write_plots
    for name, result in (('observer', clean), ('observer_drops', lossy)):
        for path in write_plots(result.analysis, args.out / name):
            print(f'wrote {path}')
    return 0


def _print_observer(title: str, result: RunResult) -> None:
    run = result.analysis
    ball = result.ball
    print(f'\n{title} ({result.sim_time:.1f} s sim, {ball.strikes if ball else 0} impacts, '
          f'{ball.drops if ball else 0} drops):')
    for o in run.observer:
        t = run.series.get(f'observer_error/{o.track_id}', (np.zeros(1),))[0]
        print(f'  track {o.track_id} (ball {o.truth_id}): {o.samples} states, covering '
              f'{t[0]:.2f}..{t[-1]:.2f} s of {run.t_start:.2f}..{run.t_end:.2f} s')
        print(f'    all states: position RMS {o.position_rms * 1000:.2f} mm, velocity RMS '
              f'{o.velocity_rms * 100:.2f} cm/s, position max {o.position_max * 1000:.1f} mm')
        if o.in_flight_position_rms is not None:
            print(f'    in flight: position RMS {o.in_flight_position_rms * 1000:.2f} mm, '
                  f'velocity RMS {o.in_flight_velocity_rms * 100:.2f} cm/s '
                  f'({o.in_flight_samples} states)')
        if o.post_impact_velocity_rms:
            print(f'    after {o.impacts_evaluated} impacts, velocity error with 1..'
                  f'{len(o.post_impact_velocity_rms)} post-impact frames: RMS '
                  + ', '.join(f'{v * 100:.1f}' for v in o.post_impact_velocity_rms)
                  + ' cm/s; max ' + ', '.join(f'{v * 100:.1f}' for v in o.post_impact_velocity_max)
                  + ' cm/s')
    tracks = len(run.observer)
    what = ('no track lost: one track covered the run' if tracks == 1 else
            'the track was lost and re-acquired' if tracks > 1 else 'no track')
    print(f'  tracks: {tracks} ({what})')


def _figures(prefix: str, result: RunResult) -> dict[str, str]:
    """The documented figures of one observer run: in-flight errors, 3-frame post-impact
    velocity error, tracks."""
    out = {f'{prefix}.tracks': str(len(result.analysis.observer))}
    if len(result.analysis.observer) != 1:
        return out
    o = result.analysis.observer[0]
    if o.in_flight_position_rms is not None:
        out[f'{prefix}.in_flight_position_rms_mm'] = f'{o.in_flight_position_rms * 1000:.2f}'
        out[f'{prefix}.in_flight_velocity_rms_cm_s'] = f'{o.in_flight_velocity_rms * 100:.2f}'
    if len(o.post_impact_velocity_rms) >= 3:
        out[f'{prefix}.post_impact_3_frames_cm_s'] = f'{o.post_impact_velocity_rms[2] * 100:.1f}'
    return out
