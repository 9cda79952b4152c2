"""PNG plots of a :class:`~juggler_bringup.bag_analysis.RunAnalysis` (matplotlib, Agg).

``height_vs_time.png``: ball height against time with the impacts and the apex set point (the
presentation of Rizzi & Koditschek's Figs. 3-5); ``return_map.png``: apex k+1 against apex k
with the identity and the set point; ``observer_error.png``: observer position and velocity
error against time. A plot without data is not written.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from .bag_analysis import STRIKERS, RunAnalysis  # noqa: E402

__all__ = ['write_plots']

_MARKERS = {'paddle': 'v', 'racket': 'v', 'floor': 'x', 'wall': 's'}


def _height_vs_time(run: RunAnalysis, path: Path) -> bool:
    truths = {k: v for k, v in run.series.items() if k.startswith('truth/')}
    if not truths:
        return False
    fig, ax = plt.subplots(figsize=(10, 4))
    for key, (t, p, _) in sorted(truths.items()):
        ball_id = int(key.split('/')[1])
        line, = ax.plot(t, p[:, 2], lw=1, label=f'ball {ball_id}')
        for impact in run.balls[ball_id].impacts:
            ax.plot(impact.t, impact.position[2], _MARKERS.get(impact.body, 'o'),
                    color=line.get_color(), ms=5)
    if run.apex_set_point is not None:
        ax.axhline(run.apex_set_point[2], color='k', ls='--', lw=0.8, label='apex set point')
    ax.set(xlabel='time [s]', ylabel='height z [m]', title='Ball height')
    ax.legend(loc='upper right', fontsize='small')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def _return_map(run: RunAnalysis, path: Path) -> bool:
    maps = {k: b.return_map for k, b in run.balls.items() if b.return_map}
    if not maps:
        return False
    fig, ax = plt.subplots(figsize=(5, 5))
    values = [h for m in maps.values() for pair in m for h in pair]
    lo, hi = min(values), max(values)
    if run.apex_set_point is not None:
        lo, hi = min(lo, run.apex_set_point[2]), max(hi, run.apex_set_point[2])
        ax.plot(run.apex_set_point[2], run.apex_set_point[2], 'k*', ms=12, label='set point')
    pad = 0.05 * (hi - lo) + 1e-3
    ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], 'k:', lw=0.8)
    for ball_id, pairs in sorted(maps.items()):
        ax.plot(*zip(*pairs), 'o', ms=4, label=f'ball {ball_id}')
    ax.set(xlabel='apex k [m]', ylabel='apex k+1 [m]', title='Apex return map')
    ax.legend(fontsize='small')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def _observer_error(run: RunAnalysis, path: Path) -> bool:
    errors = {k: v for k, v in run.series.items() if k.startswith('observer_error/')}
    if not errors:
        return False
    fig, (ax_p, ax_v) = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
    for key, (t, ep, ev) in sorted(errors.items()):
        label = f'track {key.split("/")[1]}'
        ax_p.plot(t, ep * 1000.0, lw=0.8, label=label)
        ax_v.plot(t, ev, lw=0.8, label=label)
    for ball in run.balls.values():
        for impact in ball.impacts:
            if impact.body in STRIKERS:
                ax_p.axvline(impact.t, color='0.85', lw=0.5, zorder=0)
    ax_p.set(ylabel='|position error| [mm]', title='Observer error vs truth')
    ax_v.set(xlabel='time [s]', ylabel='|velocity error| [m/s]')
    ax_p.legend(fontsize='small')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def write_plots(run: RunAnalysis, out_dir: str | Path) -> list[Path]:
    """Write the plots that have data into ``out_dir``; returns the files written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, plot in (('height_vs_time.png', _height_vs_time),
                       ('return_map.png', _return_map),
                       ('observer_error.png', _observer_error)):
        if plot(run, out / name):
            written.append(out / name)
    return written
