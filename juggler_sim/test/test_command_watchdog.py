"""The driver's command timeout: zero torque on the first tick past it, each stop timed."""

import numpy as np
import pytest

from juggler_sim.command_watchdog import CommandWatchdog

MS = 1_000_000
TAU = np.array([1.0, -2.0, 0.5])


def test_never_commanded_is_zero_torque_and_no_stop():
    dog = CommandWatchdog(20 * MS, 3)
    assert not dog.torque(0, 0).any()
    assert dog.stops == [] and not dog.stopped


def test_the_stop_lands_on_the_first_tick_past_the_timeout_and_is_timed():
    dog = CommandWatchdog(20 * MS, 3)
    dog.take(100 * MS, TAU, wall_ns=101 * MS)       # stamped 100 ms, taken at 101 ms
    for tick in range(100, 121, 2):                 # fresh up to 20 ms old
        np.testing.assert_array_equal(dog.torque(tick * MS, (tick + 1) * MS), TAU)
    assert not dog.torque(122 * MS, 125 * MS).any()  # 22 ms old; decided 3 ms late
    assert dog.stopped and len(dog.stops) == 1
    stop = dog.last_stop
    assert stop.command_age_s == pytest.approx(0.022)
    assert stop.since_taken_s == pytest.approx(0.024)   # 101 ms -> 125 ms
    assert stop.duration_s is None
    assert not dog.torque(124 * MS, 126 * MS).any() and len(dog.stops) == 1   # one stop
    dog.take(124 * MS, 2 * TAU, wall_ns=126 * MS)
    np.testing.assert_array_equal(dog.torque(126 * MS, 127 * MS), 2 * TAU)
    assert not dog.stopped and stop.duration_s == pytest.approx(0.004)
    assert stop.resumed_wall_ns == 127 * MS


def test_timeout_must_be_positive():
    with pytest.raises(ValueError, match='command_timeout'):
        CommandWatchdog(0, 3)
