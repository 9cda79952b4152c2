"""Wall-juggling scores of bag_analysis on an impact sequence with known answers, and its plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bringup_helpers import colour_pixels

from juggler_bringup.bag_analysis import (
    BallAnalysis,
    Impact,
    RunAnalysis,
    format_wall,
    parse_wall_target,
    wall_analysis,
)
from juggler_bringup.bag_plots import wall_hits_plot, wall_planes_plot
from juggler_interfaces.ballistics import GRAVITY

TAB_BLUE, TAB_RED = '#1f77b4', '#d62728'

R = 0.02
PLANE = 0.35
RATE = 500.0
#: (body, ball-centre hit x, y, apex of the flight the racket hit starts); walls and the floor
#: between. The floor breaks the run: the racket hit after it ends no wall flight.
SEQUENCE = [('racket', 0.65, -0.25, 0.80), ('wall',), ('racket', 0.66, -0.24, 0.81),
            ('wall',), ('racket', 0.64, -0.27, 0.79), ('floor',), ('racket', 0.65, -0.25, 0.80),
            ('wall',), ('racket', 0.67, -0.26, 0.80), ('wall',), ('racket', 0.65, -0.25, 0.80)]
NORMAL = (-np.sin(0.26), 0.0, np.cos(0.26))    # a racket tilted toward the wall


def _run() -> tuple[list[Impact], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Impacts and a 500 Hz truth whose racket-to-racket flights reach the listed apexes."""
    impacts, ts, ps, vs = [], [], [], []
    t = 0.0
    at = [j for j, s in enumerate(SEQUENCE) if s[0] == 'racket']
    rackets = [SEQUENCE[j] for j in at]
    for k, (_, x, y, apex) in enumerate(rackets):
        centre = np.array([x, y, PLANE])
        contact = centre - R * np.array(NORMAL)
        impacts.append(Impact(t, 0, 'racket', tuple(contact), (0, 0, -3.0), (0, 0, 3.0), NORMAL))
        vz = np.sqrt(2 * GRAVITY * (apex - PLANE))
        period = 2 * vz / GRAVITY
        for tau in np.arange(0.0, period, 1.0 / RATE)[1:]:
            ts.append(t + tau)
            ps.append((x, y, PLANE + vz * tau - 0.5 * GRAVITY * tau ** 2))
            vs.append((0.0, 0.0, vz - GRAVITY * tau))
        if k + 1 < len(rackets):
            between = SEQUENCE[at[k] + 1][0]
            impacts.append(Impact(t + 0.5 * period + 0.013, 0, between, (0.9, y, apex),
                                  (1.0, 0, 0), (-0.9, 0, 0), (-1.0, 0.0, 0.0)))
        t += period
    return impacts, (np.array(ts), np.array(ps), np.array(vs))


def test_wall_hits_runs_drops_hit_points_and_apexes() -> None:
    impacts, truth = _run()
    wall = wall_analysis(impacts, truth, target=(0.65, -0.25), apex_set_point=0.80, skip=1)
    counts = (wall.racket_hits, wall.wall_hits, wall.consecutive_wall_hits, wall.drops)
    assert counts == (6, 4, 2, 1)
    assert [h.run_index for h in wall.hits] == [1, 2, 1, 2]
    # ball centre = contact point + r n, exactly the listed point
    expected = [(0.66, -0.24), (0.64, -0.27), (0.67, -0.26), (0.65, -0.25)]
    np.testing.assert_allclose([h.position[:2] for h in wall.hits], expected, atol=1e-12)
    assert all(h.position[2] == pytest.approx(PLANE) for h in wall.hits)
    # each hit's apex is that of the flight it ended (started by the racket hit before it)
    starts = [s[3] for s in SEQUENCE if s[0] == 'racket']
    np.testing.assert_allclose([h.apex for h in wall.hits], [starts[0], starts[1], starts[3],
                                                             starts[4]], atol=2e-6)
    e = np.array(expected[1:]) - (0.65, -0.25)
    np.testing.assert_allclose(wall.hit_error_mean, e.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(wall.hit_error_rms, np.sqrt((e ** 2).mean(axis=0)), atol=1e-12)
    np.testing.assert_allclose(wall.hit_error_max, np.abs(e).max(axis=0), atol=1e-12)
    apexes = np.array([starts[1], starts[3], starts[4]])
    assert wall.apex_mean == pytest.approx(apexes.mean(), abs=2e-6)
    assert wall.apex_rms_error == pytest.approx(np.sqrt(np.mean((apexes - 0.8) ** 2)), abs=2e-6)
    text = '\n'.join(format_wall(wall))
    assert '4 wall hits, 2 consecutive' in text and 'RMS' in text


def test_wall_target_parsing() -> None:
    assert parse_wall_target('0.7,-0.2') == (0.7, -0.2)
    assert parse_wall_target('[0.6, -0.3]') == (0.6, -0.3)
    assert parse_wall_target(None) is None
    with pytest.raises(ValueError, match='x_bd,y_bd'):
        parse_wall_target('1,2,3')


def test_wall_plots(tmp_path: Path) -> None:
    impacts, truth = _run()
    wall = wall_analysis(impacts, truth, apex_set_point=0.8, skip=1)
    ball = BallAnalysis(0, impacts=impacts, wall=wall)
    run = RunAnalysis(str(tmp_path / 'no_bag'), float(truth[0][0]), float(truth[0][-1]), None,
                      {0: ball}, [], {'truth/0': truth})
    # hits used in the statistics in tab:blue; the planes: ball truth blue, next hits red
    # (this run: 71 blue pixels; 3383 blue and 636 red)
    hits = wall_hits_plot(wall, tmp_path / 'hits.png')
    assert colour_pixels(hits, TAB_BLUE) > 30
    planes = wall_planes_plot(run, 0, wall, tmp_path / 'planes.png')
    assert colour_pixels(planes, TAB_BLUE) > 1500 and colour_pixels(planes, TAB_RED) > 300
