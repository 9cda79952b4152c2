"""Analysis of a synthetic bag whose answers are known in closed form."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from bringup_helpers import colour_pixels
from synthetic_run import (
    OBSERVER_OFFSET,
    OBSERVER_VELOCITY_OFFSET,
    X0,
    Y0,
    expected_apexes,
    write_synthetic_bag,
)

from juggler_bringup.bag_analysis import analyze_bag, parse_set_point
from juggler_bringup.bag_plots import write_plots

TAB_BLUE = '#1f77b4'


@pytest.fixture(scope='module')
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('analysis') / 'synthetic'
    write_synthetic_bag(path)
    return path


def test_counts_and_runs(bag: Path) -> None:
    run = analyze_bag(bag)
    ball = run.balls[0]
    # the bag ends with a wall contact no strike follows: no wall hit (scoring's definition)
    assert (ball.strikes, ball.drops, ball.wall_hits, ball.longest_run) == (5, 1, 0, 3)
    assert len(ball.hit_points) == 5


def test_apexes_match_the_ballistic_flights(bag: Path) -> None:
    run = analyze_bag(bag)
    ball = run.balls[0]
    expected = expected_apexes()
    # The release at t = 0 is at the first sample: no apex inside that flight.
    assert [a.after_body for a in ball.apexes] == [e[3] for e in expected]
    for apex, (t, x, z, _) in zip(ball.apexes, expected):
        assert apex.t == pytest.approx(t, abs=1e-6)
        assert apex.position[0] == pytest.approx(x, abs=1e-6)
        assert apex.position[2] == pytest.approx(z, abs=1e-6)
    struck = np.array([e[2] for e in expected if e[3] == 'paddle'])
    assert ball.apex_height_mean == pytest.approx(struck.mean(), abs=1e-6)
    # Set point from the bag's custom_data: (0, 0, 0.5).
    assert run.apex_set_point == (0.0, 0.0, 0.5)
    assert ball.apex_height_rms_error == pytest.approx(
        math.sqrt(np.mean((struck - 0.5) ** 2)), abs=1e-6)
    xs = np.array([e[1] for e in expected if e[3] == 'paddle'])
    assert ball.apex_horizontal_mean == pytest.approx((xs.mean(), Y0), abs=1e-6)
    assert ball.apex_horizontal_rms_error == pytest.approx(
        math.sqrt(np.mean(xs ** 2 + Y0 ** 2)), abs=1e-6)
    assert X0 > 0  # the horizontal error is not trivially zero


def test_return_map_skips_the_drop(bag: Path) -> None:
    pairs = analyze_bag(bag).balls[0].return_map
    np.testing.assert_allclose(pairs, [(0.6, 0.4), (0.5, 0.55), (0.55, 0.45)], atol=1e-6)


def test_observer_error(bag: Path) -> None:
    (error,) = analyze_bag(bag).observer
    assert (error.track_id, error.truth_id) == (0, 0)
    assert error.position_rms == pytest.approx(np.linalg.norm(OBSERVER_OFFSET), abs=1e-9)
    assert error.velocity_rms == pytest.approx(np.linalg.norm(OBSERVER_VELOCITY_OFFSET),
                                               abs=1e-9)


def test_set_point_argument_overrides_custom_data(bag: Path) -> None:
    ball = analyze_bag(bag, apex_set_point=(0.0, 0.0, 0.6)).balls[0]
    struck = np.array([e[2] for e in expected_apexes() if e[3] == 'paddle'])
    assert ball.apex_height_rms_error == pytest.approx(
        math.sqrt(np.mean((struck - 0.6) ** 2)), abs=1e-6)
    assert parse_set_point('[1, 2, 3]') == (1.0, 2.0, 3.0)
    assert parse_set_point('0.7')[2] == 0.7
    with pytest.raises(ValueError, match='expected x,y,z'):
        parse_set_point('1,2')


def test_json_and_plots(bag: Path, tmp_path: Path) -> None:
    run = analyze_bag(bag)
    data = json.loads(run.to_json())
    assert data['balls']['0']['strikes'] == 5
    files = write_plots(run, tmp_path / 'plots')
    assert sorted(f.name for f in files) == [
        'height_vs_time.png', 'observer_error.png', 'return_map.png']
    # the series are drawn (matplotlib's first colour, tab:blue): the pixel counts of this
    # synthetic run are 1721, 116 and 12568; a plot without its data has almost none
    blue = {f.name: colour_pixels(f, TAB_BLUE) for f in files}
    assert blue['height_vs_time.png'] > 800 and blue['return_map.png'] > 50 and \
        blue['observer_error.png'] > 5000, blue


def test_bag_without_truth_is_an_explicit_error(tmp_path: Path) -> None:
    from juggler_bringup.bag_writer import BagWriter
    with BagWriter(tmp_path / 'empty') as writer:
        writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
    with pytest.raises(ValueError, match='no /sim/ball_truth'):
        analyze_bag(tmp_path / 'empty')


def test_flight_velocity_is_the_positions_velocity() -> None:
    """Semi-implicit Euler (MuJoCo's Euler): positions fly with qvel + g h / 2, which the
    central difference recovers exactly; samples next to an impact keep the reported velocity."""
    from juggler_bringup.bag_analysis import flight_velocity
    h, g = 1e-3, np.array([0.0, 0.0, -9.81])
    p, v = np.array([0.0, 0.0, 1.0]), np.array([0.1, 0.0, 2.0])
    ts, ps, vs = [], [], []
    for k in range(400):
        if k % 2 == 0:  # truth published every second physics step (500 Hz)
            ts.append(k * h), ps.append(p.copy()), vs.append(v.copy())
        v = v + h * g
        p = p + h * v
    t, pos, vel = np.array(ts), np.array(ps), np.array(vs)
    out = flight_velocity(t, pos, vel, np.array([0.2001]))
    near = np.abs(t - 0.2001) <= 2 * h
    far = ~near[1:-1]
    np.testing.assert_allclose(out[1:-1][far], (vel + 0.5 * h * g)[1:-1][far], atol=1e-9)
    np.testing.assert_array_equal(out[near], vel[near])
    np.testing.assert_array_equal(out[[0, -1]], vel[[0, -1]])
