"""Printing the experiments' figures: a set-point table line, centimetres, ordinals."""

from __future__ import annotations

from juggler_bringup.bag_analysis import apex_stats

from .harness import RunResult
from .set_point import SetPoint

#: apex statistics leave out the flights of the first impacts (the drop converging)
SKIP_IMPACTS = 10


def cm(value: float | None) -> str:
    return '   -  ' if value is None else f'{value * 100:6.2f}'


def stats_line(result: RunResult, set_point: SetPoint, skip: int = SKIP_IMPACTS) -> str:
    ball = result.ball
    stats = apex_stats(ball.apexes if ball else [], set_point.xyz, skip=skip)
    mean = '   -  ' if stats.height_mean is None else f'{stats.height_mean:6.3f}'
    return (f'{set_point.label():>26} | {ball.strikes if ball else 0:4d} | '
            f'{ball.drops if ball else 0:3d} | {stats.flights:4d} | {mean} | '
            f'{cm(stats.height_rms_error)} | {cm(stats.horizontal_rms_error)}')


STATS_HEADER = (f'{"set point (x, y) m, h above plane":>26} | hits | drp | used | mean z | '
                f'z RMS cm | xy RMS cm')


def ordinal(index: int | None) -> str:
    """1-based place of ``index`` (None: never settled)."""
    return 'never (not settled)' if index is None else str(index + 1)
