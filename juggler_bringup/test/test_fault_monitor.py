"""The fault experiment's pieces that need no graph: the monitor's drop and respawn rule, its
report lines, and the driver's stops read from a simulator log (driver_stops)."""

from __future__ import annotations

from pathlib import Path

from juggler_bringup.driver_stops import resumed_after, sim_stops, stop_report
from juggler_bringup.fault_experiment import MIN_FLIGHT_S, juggles
from juggler_bringup.fault_monitor import DropCounter, MonitorEvents, first_after


def test_a_floor_contact_after_a_strike_is_one_drop_and_respawns_within_the_budget():
    counter = DropCounter()
    counter.respawns_left = 1
    seen = [counter.impact(body) for body in ('paddle', 'paddle', 'floor', 'floor')]
    assert seen == [(True, False, False), (True, False, False), (False, True, True),
                    (False, False, False)]   # the old ball bouncing before the reset's answer
    counter.new_ball()
    seen = [counter.impact(body) for body in ('paddle', 'floor', 'floor')]
    # the new ball's drop is counted, but the budget (1) is spent: no respawn
    assert seen == [(True, False, False), (False, True, False), (False, False, False)]
    assert counter.respawns_left == 0


def test_a_new_ball_that_falls_straight_to_the_floor_is_a_drop_again():
    counter = DropCounter()
    counter.respawns_left = 2
    assert counter.impact('floor') == (False, True, True)
    counter.new_ball()
    assert counter.impact('floor') == (False, True, True)
    counter.new_ball()
    assert counter.impact('floor') == (False, True, False)
    assert counter.impact('floor') == (False, False, False)


def test_monitor_lines_are_recorded_and_other_lines_passed_on():
    events = MonitorEvents()
    assert events.take('strike 12.5\n') is None
    assert events.take('drop 13.25') is None
    assert events.take('respawned ok 13.5') is None
    assert events.take('respawned failed') is None
    assert events.take('strike 14.0') is None
    assert events.take('reset ok 15.0\n') == 'reset ok 15.0'
    assert events.strikes == [12.5, 14.0] and events.drops == [13.25]
    assert events.respawns == [13.5]
    assert first_after(events.strikes, 12.5) == 14.0
    assert first_after(events.strikes, 14.0) is None


LOG = """\
[INFO] [100.0] [juggler_sim]: all subscribers matched: starting real time, tick 0 at 1000.000 s (wall clock)
[WARN] [101.0] [juggler_sim]: zero torque from t = 2.000 s: 18.0 ms after taking the last command, which was 22.0 ms old at that tick (command_timeout 20 ms)
[INFO] [101.5] [juggler_sim]: resumed at t = 5.500 s: zero torque for 3.500 s
[WARN] [102.0] [juggler_sim]: zero torque from t = 7.000 s: 0.0 ms after taking the last command, which was 22.0 ms old at that tick (command_timeout 20 ms)
"""  # noqa: E501


def test_the_simulators_stops_in_wall_clock(tmp_path: Path):
    log = tmp_path / 'juggler_sim.log'
    log.write_text(LOG)
    stops = sim_stops(log)
    assert [(s.at, s.since_taken_ms, s.command_age_ms, s.resumed) for s in stops] == [
        (1002.0, 18.0, 22.0, 1005.5), (1007.0, 0.0, 22.0, None)]
    assert resumed_after(stops, 1003.0) == 1005.5
    assert resumed_after(stops, 1005.5) is None
    stop, text = stop_report(stops, 1001.99, 1005.0)
    assert stop is stops[0] and 'zero torque 18.0 ms after' in text
    going, text = stop_report(stops, 1003.0, 1004.0)
    assert going is None and 'already at zero torque' in text and '1000 ms before' in text
    assert stop_report(stops, 1005.6, 1006.0) == (None, 'no zero-torque stop in the window')


def test_a_ball_dribbling_on_the_paddle_is_not_counted_as_juggles():
    flight = MIN_FLIGHT_S + 0.3
    dribble = MIN_FLIGHT_S / 3
    strikes = [10.0, 10.0 + flight, 10.0 + flight + dribble, 10.0 + flight + 2 * dribble,
               10.0 + 2 * flight + 2 * dribble]
    assert juggles(list(reversed(strikes))) == 3
    assert juggles([]) == 0
