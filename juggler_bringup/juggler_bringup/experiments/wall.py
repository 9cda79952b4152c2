"""Experiment 6: wall juggling (the ``wall`` scenario): N wall hits in a row?"""

from __future__ import annotations

import argparse

from juggler_bringup import scenario as scenarios

from .harness import WALL_RECORD_TOPICS, GraphRun, RunResult, run_retrying, seed_overrides

#: racket hits before the first wall hit (the paddle phase until the apex exceeds 0.75 m)
WALL_PADDLE_HITS = 2
#: sim seconds per wall flight (x_bd = 0.65, apex 0.80 m) and before the first wall hit
WALL_FLIGHT_S, WALL_START_S = 0.62, 2.0


def exp_wall(args: argparse.Namespace) -> int:
    """The ``wall`` scenario (six processes, rendered 120 Hz cameras with 0.5 px noise) until
    ``--hits`` wall hits after the paddle phase, or a drop; scored from the bag's ground truth."""
    sc = scenarios.load('wall')
    height = float(sc.parameter('wall_law', 'apex_height', 0.8))
    target = (float(sc.parameter('wall_law', 'x_bd', 0.65)),
              float(sc.parameter('wall_law', 'y_bd', -0.25)))
    print(f'wall: the wall scenario in lockstep until {args.hits} wall hits (or a drop); target '
          f'(x_bd, y_bd) = ({target[0]:.2f}, {target[1]:.2f}) m, apex set point {height:.2f} m, '
          f'seed {args.seed}')
    racket_hits = args.hits + WALL_PADDLE_HITS + 1
    max_wall = args.max_wall * 60 if args.max_wall else None

    def attempt() -> RunResult:
        with GraphRun('wall', seed_overrides(args.seed), args.out, scenario='wall',
                      record_topics=WALL_RECORD_TOPICS) as run:
            run.until(lambda: run.probe.strikes >= racket_hits or run.probe.drops > 0,
                      max_sim=WALL_START_S + WALL_FLIGHT_S * racket_hits + 5.0,
                      max_wall=max_wall)
            return run.finish(None)

    result = run_retrying(attempt)
    ball = result.ball
    wall = ball.wall if ball else None
    if wall is None:
        print(f'wall: no wall impact in {result.bag}')
        return 1
    from juggler_bringup.bag_analysis import format_wall
    print(f'\nwall results ({result.bag}):')
    for line in format_wall(wall):
        print(line)
    print(f'  took {result.sim_time:.1f} s sim, {result.wall_time / 60:.1f} min wall '
          f'(real-time factor {result.sim_time / result.wall_time:.2f})')
    from juggler_bringup.bag_plots import write_plots
    for path in write_plots(result.analysis, args.out / 'plots'):
        print(f'wrote {path}')
    args.figures['wall.consecutive_wall_hits'] = str(wall.consecutive_wall_hits)
    if wall.hit_error_rms is not None:
        rx, ry = wall.hit_error_rms
        args.figures['wall.hit_point_rms_cm'] = f'({rx * 100:.2f}, {ry * 100:.2f})'
    if wall.apex_rms_error is not None:
        args.figures['wall.apex_rms_error_cm'] = f'{wall.apex_rms_error * 100:.2f}'
    met = wall.consecutive_wall_hits >= args.hits
    print(f'  {wall.consecutive_wall_hits} consecutive wall hits '
          f'{">=" if met else "<"} {args.hits} asked')
    return 0 if met else 1
