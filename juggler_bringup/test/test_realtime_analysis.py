"""Timing figures of a real-time bag: latency, missed ticks, CPU per sim second."""

import math

import pytest

from juggler_bringup.bag_analysis.realtime import cpu_per_sim_second, latency_stats, missed_ticks

MS = 1_000_000


def test_latency_is_from_exposure_to_the_first_command_carrying_it():
    commands = [(110 * MS, 100 * MS), (112 * MS, 100 * MS), (108 * MS, 0),   # 0: no frame
                (130 * MS, 117 * MS), (128 * MS, 117 * MS)]                   # out of order
    stats = latency_stats(commands)
    assert stats.frames == 2
    assert stats.max_ms == pytest.approx(11.0)
    assert stats.p50_ms == pytest.approx(10.5)
    assert latency_stats([(5 * MS, 0)]) is None


def test_missed_ticks_from_stamp_gaps():
    stamps = [0, 2, 4, 10, 12, 12, 14]          # ms; 6 and 8 missing, 12 repeated
    assert missed_ticks([s * MS for s in stamps]) == (6, 2)


def test_cpu_per_sim_second():
    cpu = cpu_per_sim_second({'a': [(3.0, 1.5), (1.0, 0.5)], 'b': [(1.0, 0.0)]})
    assert cpu == {'a': pytest.approx(0.5)}
    assert not math.isnan(cpu['a'])


def test_observer_error_of_the_states_in_use():
    from juggler_bringup.bag_analysis.realtime import observer_in_use
    truth = {(t * MS, 0): ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0)) for t in (0, 2, 4, 100)}
    states = {(0, 0): ((0.003, 0.0, 1.0), (0.0, 0.0, 0.0)),      # 3 mm off, at the impact
              (2 * MS, 0): ((0.0, 0.004, 1.0), (0.0, 0.0, 0.0)),
              (100 * MS, 0): ((0.0, 0.0, 1.0), (0.0, 0.1, 0.0)),  # in flight: 10 cm/s off
              (6 * MS, 0): ((9.0, 9.0, 9.0), (0.0, 0.0, 0.0))}    # no truth at 6 ms: not used
    o = observer_in_use(states, truth, impacts_ns=[1 * MS])
    assert o.states == 3 and o.in_flight_states == 1
    assert o.position_rms_mm == pytest.approx(math.sqrt((9 + 16) / 3))
    assert o.in_flight_position_rms_mm == pytest.approx(0.0)
    assert o.in_flight_velocity_rms_cm_s == pytest.approx(10.0)
