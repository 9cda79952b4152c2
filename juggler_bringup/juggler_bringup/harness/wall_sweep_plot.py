"""Plot of an x_bd sweep of the MuJoCo wall-juggling loop against the eq. (24) range (matplotlib,
Agg).

Left: x_b[i] - x_bd at the racket hits of the wall phase, one line per target (solid: inside eq.
(24),
dashed: outside). Right: wall hits reached (of the run's length) and the final hit-point error per
target, with the eq. (24) boundary (1 + e_w)(l - r) / (2 + e_w) marked.
"""

from __future__ import annotations

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from juggler_control.wall_law import x_bd_range  # noqa: E402


def plot_sweep(results: list, path: str) -> None:
    """``results``: wall_mujoco_loop.LoopResult per target x_bd, in sweep order."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.5))
    lo = x_bd_range(results[0].params)[0]
    cmap = plt.get_cmap('viridis')
    targets = np.array([r.params.x_bd for r in results])
    finals, counts = [], []
    for k, r in enumerate(results):
        x_bd = r.params.x_bd
        e = (
            r.wall_hit_points(skip=0)[:, 0] - x_bd
            if r.wall_hit_points(skip=0).size
            else np.zeros(0)
        )
        inside = x_bd > lo
        ax.plot(
            np.arange(len(e)),
            100 * e,
            "-" if inside else "--",
            color=cmap(k / max(1, len(results) - 1)),
            label=f"x_bd {x_bd:.3f}{'' if inside else ' (outside)'}",
        )
        finals.append(100 * abs(e[-1]) if len(e) else np.nan)
        counts.append(r.consecutive_wall_hits())
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set_xlabel('wall hit i')
    ax.set_ylabel('x_b[i] - x_bd (cm)')
    ax.set_title('hit point x per wall hit (MuJoCo, task-space control, noisy estimate)')
    ax.legend(fontsize=7, ncol=2)
    bx.bar(targets, counts, width=0.6 * np.min(np.diff(targets)) if len(targets) > 1 else 0.01,
           color=['tab:green' if t > lo else 'tab:red' for t in targets])
    bx.axvline(lo, color='k', ls=':', label=f'eq. (24) lower bound {lo:.3f} m')
    bx.set_xlabel('x_bd (m)')
    bx.set_ylabel('consecutive wall hits')
    tx = bx.twinx()
    tx.plot(targets, finals, 'ko-', ms=3, label='|final error| (cm)')
    tx.set_ylabel('|x_b - x_bd| at the last hit (cm)')
    bx.legend(loc='upper left', fontsize=8)
    tx.legend(loc='upper right', fontsize=8)
    bx.set_title('convergence inside eq. (24), loss outside')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


__all__ = ['plot_sweep']
