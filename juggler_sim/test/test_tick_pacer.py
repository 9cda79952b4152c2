"""The real-time tick pacer: late wake-ups are missed cycles, never waited for."""

import pytest

from juggler_sim.tick_pacer import TickPacer

MS = 1_000_000


def test_on_time_wake_ups_serve_one_tick_each():
    pacer = TickPacer(2 * MS, start_ns=10 * MS)
    assert pacer.serve(10 * MS + MS) == (0, 0)            # before tick 1's instant
    assert pacer.serve(12 * MS + 100) == (1, 0)           # tick 1
    assert pacer.serve(12 * MS + 900) == (0, 0)           # woke twice in one period
    assert pacer.serve(14 * MS) == (1, 0) and pacer.served == 2
    assert pacer.lateness_ns(14 * MS + 300) == 300


def test_a_late_wake_up_skips_to_the_newest_tick_and_counts_the_missed():
    pacer = TickPacer(2 * MS, start_ns=0)
    assert pacer.serve(2 * MS) == (1, 0)
    assert pacer.serve(11 * MS) == (4, 3)                 # ticks 2, 3, 4 missed; 5 served
    assert pacer.served == 5
    assert pacer.serve(12 * MS) == (1, 0)


def test_period_must_be_positive():
    with pytest.raises(ValueError, match='period_ns'):
        TickPacer(0, 0)
