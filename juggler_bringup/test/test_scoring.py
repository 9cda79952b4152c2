"""Each scoring definition pinned on synthetic contact sequences with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_bringup.scoring import (
    ARM,
    FLOOR,
    PADDLE,
    RACKET,
    WALL,
    Impact,
    apex_between,
    count_drops,
    flight_apexes,
    hit_point,
    hit_point_errors,
    longest_run,
    longest_wall_run,
    struck_apexes,
    tally,
    wall_hit_flags,
)
from juggler_interfaces.ballistics import GRAVITY


def test_the_body_names_are_the_simulators() -> None:
    from juggler_sim.scene import ROBOTS
    categories = {c for robot in ROBOTS.values() for _, c in robot.surface_categories}
    assert {PADDLE, RACKET, WALL, FLOOR} == categories
    # every other geom of the arm is reported as ARM (juggler_sim.world)
    assert ARM == 'arm'


@pytest.mark.parametrize('bodies, drops', [
    ([], 0),
    ([PADDLE, PADDLE], 0),
    ([PADDLE, FLOOR], 1),
    ([PADDLE, FLOOR, FLOOR, FLOOR, FLOOR], 1),          # bouncing on the floor: one drop
    ([FLOOR, FLOOR], 1),                                # released over the floor
    ([PADDLE, FLOOR, FLOOR, PADDLE, PADDLE, FLOOR], 2),  # respawned, dropped again
    ([RACKET, WALL, RACKET, ARM, FLOOR, FLOOR], 1),     # glanced off the arm, then the floor
    ([RACKET, ARM, RACKET], 0),                         # the arm alone is no drop
])
def test_a_drop_is_the_first_floor_contact_after_anything_else(bodies: list[str],
                                                                drops: int) -> None:
    assert count_drops(bodies) == drops
    assert tally(bodies).drops == drops


def test_strikes_are_paddle_and_racket_contacts_only() -> None:
    bodies = [PADDLE, WALL, RACKET, FLOOR, ARM, 'ball', PADDLE]
    assert tally(bodies).strikes == 3


def test_a_run_of_strikes_ends_at_the_floor_or_the_arm() -> None:
    assert longest_run([PADDLE] * 3 + [FLOOR] + [PADDLE] * 2) == 3
    assert longest_run([PADDLE] * 2 + [ARM] + [PADDLE] * 4) == 4
    assert longest_run([RACKET, WALL, RACKET, WALL, RACKET]) == 3   # the wall is no fault


def test_a_wall_hit_is_a_strike_whose_flight_met_the_wall() -> None:
    bodies = [RACKET, WALL, RACKET, RACKET, WALL, FLOOR, RACKET, WALL, RACKET, WALL, RACKET]
    assert wall_hit_flags(bodies) == [(0, False), (2, True), (3, False), (6, False), (8, True),
                                      (10, True)]
    counts = tally(bodies)
    assert (counts.strikes, counts.wall_hits, counts.drops) == (6, 3, 1)
    # the racket hit at 3 came without the wall: the run 1 ended; 8 and 10 make a run of 2
    assert counts.longest_wall_run == longest_wall_run(bodies) == 2


def test_a_wall_run_ends_at_an_arm_contact() -> None:
    assert longest_wall_run([RACKET, WALL, RACKET, WALL, ARM, RACKET, WALL, RACKET]) == 1


def test_the_hit_point_is_the_ball_centre_at_contact() -> None:
    normal = (-np.sin(0.3), 0.0, np.cos(0.3))
    impact = Impact(1.0, 0, RACKET, (0.6, -0.2, 0.3), (0, 0, -3), (0, 0, 3), normal)
    np.testing.assert_allclose(hit_point(impact, radius=0.02),
                               (0.6 - 0.02 * np.sin(0.3), -0.2, 0.3 + 0.02 * np.cos(0.3)))


def test_hit_point_errors_are_mean_rms_and_max_against_the_target() -> None:
    points = [(0.66, -0.25, 0.3), (0.64, -0.22, 0.3)]
    mean, rms, worst = hit_point_errors(points, (0.65, -0.25))
    np.testing.assert_allclose(mean, (0.0, 0.015), atol=1e-15)
    np.testing.assert_allclose(rms, (0.01, np.sqrt(0.03 ** 2 / 2)), atol=1e-15)
    np.testing.assert_allclose(worst, (0.01, 0.03), atol=1e-15)
    assert all(np.isnan(x).all() for x in hit_point_errors(np.zeros((0, 2)), (0.0, 0.0)))


def _parabola(t0: float, z0: float, vz0: float, vx: float, rate: float = 500.0
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    tau = np.arange(1, int(2 * vz0 / GRAVITY * rate)) / rate
    p = np.column_stack([vx * tau, np.zeros_like(tau), z0 + vz0 * tau - 0.5 * GRAVITY * tau ** 2])
    v = np.column_stack([np.full_like(tau, vx), np.zeros_like(tau), vz0 - GRAVITY * tau])
    return t0 + tau, p, v


def test_the_apex_is_the_parabolas_top_between_samples() -> None:
    t, p, v = _parabola(0.0, 0.07, 3.0, 0.1)
    t_apex = 3.0 / GRAVITY
    found = apex_between(t, p, v, -np.inf, np.inf)
    assert found is not None
    assert found[0] == pytest.approx(t_apex, abs=1e-12)
    np.testing.assert_allclose(found[1], (0.1 * t_apex, 0.0, 0.07 + 4.5 / GRAVITY), atol=1e-12)


def test_a_flight_cut_before_its_top_has_no_apex() -> None:
    t, p, v = _parabola(0.0, 0.07, 3.0, 0.0)
    assert apex_between(t, p, v, -np.inf, 0.2) is None     # still rising at the cut
    assert apex_between(t, p, v, 0.4, np.inf) is None      # already falling at the start
    assert apex_between(t, p, v, 0.1, 0.1 + 1.5 / 500) is None   # fewer than 3 samples


def test_flight_apexes_name_what_started_each_flight() -> None:
    t1, p1, v1 = _parabola(0.0, 0.07, 3.0, 0.0)
    end = t1[-1] + 1 / 500
    t2, p2, v2 = _parabola(end, 0.07, 2.0, 0.0)
    t, p, v = np.concatenate([t1, t2]), np.vstack([p1, p2]), np.vstack([v1, v2])
    impacts = [Impact(0.0, 0, PADDLE, (0, 0, 0.05), (0, 0, -3), (0, 0, 3)),
               Impact(end, 0, FLOOR, (0, 0, 0), (0, 0, -3), (0, 0, 2))]
    apexes = flight_apexes(t, p, v, impacts)
    assert [a.after_body for a in apexes] == [PADDLE, FLOOR]
    assert [a.after_body for a in struck_apexes(apexes)] == [PADDLE]
    assert apexes[1].position[2] == pytest.approx(0.07 + 2.0 / GRAVITY)
