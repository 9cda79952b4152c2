"""PNG plots of a :class:`~juggler_bringup.bag_analysis.RunAnalysis` (matplotlib, Agg).

``height_vs_time.png``: ball height against time with the impacts and the apex set point (the
presentation of Rizzi & Koditschek's Figs. 3-5); ``return_map.png``: apex k+1 against apex k
with the identity and the set point; ``observer_error.png``: observer position and velocity
error against time. Wall juggling (a ball with wall hits), the presentation of the paper's Fig. 8:
``wall_hits.png`` (ball-centre hit point x, y and flight apex per wall hit against time, with
x_bd, y_bd and the height set point; the (x, y) hit points as a scatter around the target),
``wall_trajectories.png`` (ball and racket x, y, z against time over the first seconds of the
wall phase; racket = the point where the ball centre meets its face, from /joint_states through
the arm's forward kinematics) and ``wall_planes.png`` (the ball's path over the first wall hits
in the (x, z) and (y, z) planes). A plot without data is not written.

Experiment figures (juggler_bringup.experiments): ``apex_trace_plot`` (apex height and horizontal
error per flight), ``setpoint_runs_plot``, ``setpoint_change_plot``, ``bifurcation_plot`` (Fig. 4:
apex heights against kappa1, the ideal-paddle core overlaid) and ``return_maps_plot``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
from typing import Mapping, Sequence  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .bag_analysis import Apex, RunAnalysis, WallAnalysis, apex_errors, read_joint_states  # noqa: E402
from .scoring import FLOOR, PADDLE, RACKET, STRIKERS, WALL  # noqa: E402

__all__ = ['apex_trace_plot', 'bifurcation_plot', 'return_maps_plot', 'setpoint_change_plot',
           'setpoint_runs_plot', 'wall_hits_plot', 'wall_planes_plot', 'wall_trajectories_plot',
           'write_plots']

XYZ = Sequence[float]

_MARKERS = {PADDLE: 'v', RACKET: 'v', FLOOR: 'x', WALL: 's'}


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


def _wall_ball(run: RunAnalysis) -> tuple[int, WallAnalysis] | None:
    """The ball with the most wall hits (None: no wall hits in the run)."""
    walls = [(b.wall.wall_hits, k, b.wall) for k, b in run.balls.items()
             if b.wall is not None and b.wall.hits]
    if not walls:
        return None
    _, ball_id, wall = max(walls)
    return ball_id, wall


def wall_hits_plot(wall: WallAnalysis, path: Path, title: str | None = None) -> Path:
    """Hit point x, y and flight apex per wall hit against time, and the (x, y) scatter."""
    t = np.array([h.t for h in wall.hits])
    xy = np.array([h.position[:2] for h in wall.hits])
    apex = np.array([np.nan if h.apex is None else h.apex for h in wall.hits])
    used = np.arange(len(wall.hits)) >= wall.skip
    fig = plt.figure(figsize=(12, 6.5))
    grid = fig.add_gridspec(3, 2, width_ratios=(2.2, 1.0))
    ax_x = fig.add_subplot(grid[0, 0])
    ax_y = fig.add_subplot(grid[1, 0], sharex=ax_x)
    ax_z = fig.add_subplot(grid[2, 0], sharex=ax_x)
    ax_s = fig.add_subplot(grid[:, 1])
    rows = ((ax_x, xy[:, 0], wall.target[0], 'hit x [m]', 'x_bd'),
            (ax_y, xy[:, 1], wall.target[1], 'hit y [m]', 'y_bd'),
            (ax_z, apex, wall.apex_set_point, 'flight apex z [m]', 'apex set point'))
    for ax, values, goal, label, goal_label in rows:
        ax.plot(t[~used], values[~used], '.', color='0.6', ms=3)
        ax.plot(t[used], values[used], '.', color='tab:blue', ms=3)
        if goal is not None:
            ax.axhline(goal, color='k', ls='--', lw=0.8, label=f'{goal_label} {goal:.2f} m')
            ax.legend(fontsize='small', loc='upper right')
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
    ax_z.set_xlabel('time [s]')
    e = xy[used] - np.asarray(wall.target)
    ax_s.plot(e[:, 0] * 100, e[:, 1] * 100, '.', ms=3, alpha=0.6, label='hit points')
    for radius in (1.0, 2.0):
        ang = np.linspace(0.0, 2 * np.pi, 200)
        ax_s.plot(radius * np.cos(ang), radius * np.sin(ang), 'k:', lw=0.7)
    ax_s.plot(0, 0, 'r+', ms=14, mew=2, label='(x_bd, y_bd)')
    if wall.hit_error_mean is not None:
        mx, my = (v * 100 for v in wall.hit_error_mean)
        ax_s.plot(mx, my, 'kx', ms=10, mew=2, label=f'mean ({mx:+.2f}, {my:+.2f}) cm')
    ax_s.set(xlabel='hit x - x_bd [cm]', ylabel='hit y - y_bd [cm]', aspect='equal',
             title='hit points (circles 1 and 2 cm)')
    ax_s.grid(True, lw=0.3)
    ax_s.legend(fontsize='small', loc='upper right')
    if title is None:
        title = (f'{wall.wall_hits} wall hits, {wall.consecutive_wall_hits} consecutive without a '
                 f'drop; ball centre at each racket hit (grey: first {wall.skip}, not in the '
                 f'statistics)')
    ax_x.set_title(title, fontsize='medium')
    return _save(fig, path)


def _racket_points(q: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Where a ball centre meets the racket face (p_R + (r + t/2) n) for each joint row."""
    from juggler_description.wall_arm_kinematics import default_wall_arm, racket_frame

    from .scoring import BALL_RADIUS
    arm = default_wall_arm()
    order = [list(names).index(n) for n in arm.names]
    d = BALL_RADIUS + arm.racket_thickness / 2.0
    out = np.empty((len(q), 3))
    for k, row in enumerate(q[:, order]):
        r, p = racket_frame(row, arm)
        out[k] = p + d * r[:, 2]
    return out


def wall_trajectories_plot(run: RunAnalysis, ball_id: int, wall: WallAnalysis, path: Path,
                           duration: float = 15.0) -> Path | None:
    """Fig. 8 (left): ball and racket x, y, z against time from the start of the run."""
    truth = run.series.get(f'truth/{ball_id}')
    if truth is None:
        return None
    t0 = run.t_start
    t1 = min(run.t_end, t0 + duration)
    tb, pb, _ = truth
    inside = (tb >= t0) & (tb <= t1)
    tq, names, q = read_joint_states(run.bag, t0, t1)
    racket = None
    if len(tq) and {'joint1', 'joint2', 'joint3', 'joint5', 'joint6'} <= set(names):
        step = max(1, len(tq) // 3000)
        tq, q = tq[::step], q[::step]
        racket = _racket_points(q, names)
    fig, axes = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
    hits = [h for h in wall.hits if t0 <= h.t <= t1]
    hit_z = float(np.mean([h.position[2] for h in wall.hits]))
    goals = (wall.target[0], wall.target[1], hit_z)
    goal_labels = ('x_bd', 'y_bd', 'mean hit height')
    for j, (ax, axis) in enumerate(zip(axes, 'xyz')):
        ax.plot(tb[inside], pb[inside, j], '-', lw=1.0, color='tab:blue', label='ball (truth)')
        if racket is not None:
            ax.plot(tq, racket[:, j], '--', lw=1.0, color='tab:orange',
                    label='racket face + r (joint states, FK)')
        ax.axhline(goals[j], color='k', lw=0.8, label=f'{goal_labels[j]} {goals[j]:.3f} m')
        ax.plot([h.t for h in hits], [h.position[j] for h in hits], 'v', color='tab:red', ms=4,
                label='wall hit' if j == 0 else None)
        ax.set_ylabel(f'{axis} [m]')
        ax.grid(True, lw=0.3)
        ax.legend(fontsize='x-small', loc='upper right', ncol=2)
    axes[0].set_title(f'Ball and racket, first {t1 - t0:.0f} s (Fig. 8 left)', fontsize='medium')
    axes[-1].set_xlabel('time [s]')
    return _save(fig, path)


def wall_planes_plot(run: RunAnalysis, ball_id: int, wall: WallAnalysis, path: Path,
                     hits: int = 5) -> Path | None:
    """Fig. 8 (right): the ball's path over the first ``hits`` wall hits, (x, z) and (y, z)."""
    truth = run.series.get(f'truth/{ball_id}')
    if truth is None or len(wall.hits) < 2:
        return None
    first = wall.hits[:hits + 1]
    tb, pb, _ = truth
    inside = (tb >= first[0].t) & (tb <= first[-1].t)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5), sharey=True)
    for ax, j, axis, goal in ((axes[0], 0, 'x', wall.target[0]), (axes[1], 1, 'y', wall.target[1])):
        ax.plot(pb[inside, j], pb[inside, 2], '-', lw=0.8, color='tab:blue', label='ball (truth)')
        ax.plot(first[0].position[j], first[0].position[2], 'o', color='tab:blue', ms=8,
                label='first wall hit')
        ax.plot([h.position[j] for h in first[1:]], [h.position[2] for h in first[1:]], 'v',
                color='tab:red', ms=6, label='next hits')
        ax.plot(goal, float(np.mean([h.position[2] for h in first])), 'o', mfc='none',
                color='tab:red', ms=12, mew=1.5, label=f'target {axis} = {goal:.2f} m')
        ax.set(xlabel=f'{axis} [m]', title=f'({axis}, z) plane')
        ax.grid(True, lw=0.3)
    axes[0].axvline(0.88, color='0.4', lw=2, label='wall (ball centre)')
    axes[0].set_ylabel('z [m]')
    axes[0].legend(fontsize='x-small', loc='upper left')
    fig.suptitle(f'Ball path from wall hit 1 to {len(first)} (Fig. 8 right)', fontsize='medium')
    return _save(fig, path)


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
    wall = _wall_ball(run)
    if wall is not None:
        ball_id, analysis = wall
        written.append(wall_hits_plot(analysis, out / 'wall_hits.png'))
        for name, plot in (('wall_trajectories.png', wall_trajectories_plot),
                           ('wall_planes.png', wall_planes_plot)):
            path = plot(run, ball_id, analysis, out / name)
            if path is not None:
                written.append(path)
    return written


# -- experiment figures ------------------------------------------------------------------------
def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _two_panels(title: str, x_label: str, width: float = 10.0):
    fig, (ax_z, ax_h) = plt.subplots(2, 1, figsize=(width, 6), sharex=True)
    ax_z.set(ylabel='apex height z [m]', title=title)
    ax_h.set(xlabel=x_label, ylabel='apex horizontal error [cm]')
    for ax in (ax_z, ax_h):
        ax.grid(True, lw=0.3)
    return fig, ax_z, ax_h


def apex_trace_plot(traces: Mapping[str, Sequence[Apex]], set_point: XYZ, path: Path,
                    title: str = 'Apexes', kicks: Sequence[float] = (),
                    horizontal_tolerance: float | None = None) -> Path:
    """Apex height and horizontal distance to the set point of each flight, against time."""
    fig, ax_z, ax_h = _two_panels(title, 'time [s]')
    for label, apexes in traces.items():
        t = [a.t for a in apexes]
        _, horizontal = apex_errors(apexes, set_point)
        ax_z.plot(t, [a.position[2] for a in apexes], '.', ms=5, label=label)
        ax_h.plot(t, horizontal * 100.0, '.', ms=5, label=label)
    ax_z.axhline(set_point[2], color='k', ls='--', lw=0.8,
                 label=f'set point {set_point[2]:.3f} m')
    if horizontal_tolerance is not None:
        ax_h.axhline(horizontal_tolerance * 100.0, color='r', ls='--', lw=0.8,
                     label=f'{horizontal_tolerance * 100:.0f} cm')
    for k, t_kick in enumerate(kicks):
        for ax in (ax_z, ax_h):
            ax.axvline(t_kick, color='tab:orange', lw=0.6, label='kick' if k == 0 and ax is ax_z
                       else None)
    ax_h.set_ylim(bottom=0.0)
    ax_z.legend(fontsize='small', loc='lower right')
    if horizontal_tolerance is not None:
        ax_h.legend(fontsize='small', loc='upper right')
    return _save(fig, path)


def setpoint_runs_plot(runs: Mapping[str, tuple[XYZ, Sequence[Apex]]], skip: int,
                       path: Path) -> Path:
    """One run per set point: apex height and horizontal error per flight, set points dashed."""
    fig, ax_z, ax_h = _two_panels('Apexes per set point (one run each, from a drop)',
                                  'flight (paddle impact) number', width=9.0)
    for label, (set_point, apexes) in runs.items():
        n = np.arange(1, len(apexes) + 1)
        _, horizontal = apex_errors(apexes, set_point)
        line, = ax_z.plot(n, [a.position[2] for a in apexes], '.-', lw=0.6, ms=4, label=label)
        ax_z.axhline(set_point[2], color=line.get_color(), ls='--', lw=0.8)
        ax_h.plot(n, horizontal * 100.0, '.-', lw=0.6, ms=4, color=line.get_color())
    for ax in (ax_z, ax_h):
        ax.axvspan(0.5, skip + 0.5, color='0.92', zorder=0)
    ax_h.text(skip + 0.7, 0.98, f'statistics after flight {skip}',
              transform=ax_h.get_xaxis_transform(),
              va='top', fontsize='small')
    ax_h.set_ylim(bottom=0.0)
    ax_z.legend(fontsize='x-small', loc='upper left', bbox_to_anchor=(1.01, 1.0),
                title='(x, y) m, h above z=0.07')
    return _save(fig, path)


def setpoint_change_plot(apexes: Sequence[Apex], t_change: float, old: XYZ, new: XYZ,
                         path: Path) -> Path:
    """Apex height and horizontal error to the set point in force, across a set-point change."""
    fig, ax_z, ax_h = _two_panels(
        f'Set-point change while juggling: apex ({old[0]:+.2f}, {old[1]:.2f}, {old[2]:.2f}) -> '
        f'({new[0]:+.2f}, {new[1]:.2f}, {new[2]:.2f}) m at {t_change:.1f} s', 'time [s]')
    t = np.array([a.t for a in apexes])
    before = [a for a in apexes if a.t < t_change]
    after = [a for a in apexes if a.t >= t_change]
    _, h_before = apex_errors(before, old)
    _, h_after = apex_errors(after, new)
    ax_z.plot(t, [a.position[2] for a in apexes], 'o', ms=3, label='apex (truth)')
    t0, t1 = (t.min(), t.max()) if t.size else (0.0, t_change)
    ax_z.step([t0, t_change, t1], [old[2], new[2], new[2]], 'k--', where='post', lw=0.8,
              label='set point')
    ax_h.plot([a.t for a in before] + [a.t for a in after],
              np.concatenate([h_before, h_after]) * 100.0, 'o', ms=3)
    for ax in (ax_z, ax_h):
        ax.axvline(t_change, color='tab:red', lw=0.8)
    ax_h.set_ylim(bottom=0.0)
    ax_h.set_ylabel('horizontal error to set point [cm]')
    ax_z.legend(fontsize='small', loc='lower right')
    return _save(fig, path)


def bifurcation_plot(measured: Mapping[float, Sequence[float]],
                     ideal: Mapping[float, Sequence[float]], set_height: float,
                     path: Path) -> Path:
    """Fig. 4: apex heights of the last flights against kappa1, graph vs ideal-paddle core."""
    fig, ax = plt.subplots(figsize=(8, 5))
    for k, (value, heights) in enumerate(sorted(ideal.items())):
        ax.plot([value] * len(heights), heights, '.', color='0.55', ms=4,
                label='ideal-paddle core' if k == 0 else None)
    for k, (value, heights) in enumerate(sorted(measured.items())):
        ax.plot([value] * len(heights), heights, 'o', mfc='none', color='tab:blue', ms=6,
                label='graph (MuJoCo, vision, torque loop)' if k == 0 else None)
    ax.axhline(set_height, color='k', ls='--', lw=0.8, label=f'set point {set_height:.2f} m')
    ax.set(xlabel='energy gain kappa1 [s^2/m^2]', ylabel='apex height z [m]',
           title='Apex heights of the last flights vs kappa1 (period doubling, Fig. 4)')
    ax.grid(True, lw=0.3)
    ax.legend(fontsize='small')
    return _save(fig, path)


def return_maps_plot(maps: Mapping[str, Sequence[tuple[float, float]]], set_height: float,
                     path: Path) -> Path:
    """Apex return maps (apex k -> apex k+1) of a few runs, with the identity and the set point."""
    fig, ax = plt.subplots(figsize=(6, 6))
    values = [h for pairs in maps.values() for pair in pairs for h in pair] + [set_height]
    lo, hi = min(values), max(values)
    pad = 0.05 * (hi - lo) + 1e-3
    ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], 'k:', lw=0.8, label='identity')
    ax.plot(set_height, set_height, 'k*', ms=12, label='set point')
    for label, pairs in maps.items():
        if pairs:
            ax.plot(*zip(*pairs), 'o-', lw=0.4, ms=4, label=label)
    ax.set(xlabel='apex k [m]', ylabel='apex k+1 [m]',
           title='Apex return map (every flight from the drop on)',
           xlim=(lo - pad, hi + pad), ylim=(lo - pad, hi + pad), aspect='equal')
    ax.grid(True, lw=0.3)
    ax.legend(fontsize='small')
    return _save(fig, path)
