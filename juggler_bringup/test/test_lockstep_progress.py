"""The lockstep watchdog waits for a run as long as its sim time advances (however slowly) and
names a stalled one; a fake clock stands in for the wall clock, so the test takes no time."""

import pytest

from juggler_bringup.lockstep_progress import DriverStalled, ProgressWatchdog


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_a_slow_but_progressing_run_is_waited_for():
    """8 sim s at 1 ms of sim time per 60 s wall (5.5 days): every gap is below the stall
    window, so it is never given up, and progress lines come every report_s."""
    clock = FakeClock()
    dog = ProgressWatchdog('slow', 8.0, start_s=300.0, stall_s=90.0, report_s=15.0, clock=clock)
    clock.now = 250.0          # a slow start, inside start_s
    assert dog.update(None) is not None       # a progress line: waiting for the first sample
    sim, lines = 0.0, []
    while sim < 8.0:
        clock.now += 60.0
        sim += 0.001
        line = dog.update(sim)
        if line:
            lines.append(line)
    assert clock.now > 400_000.0
    assert dog.sim_time == pytest.approx(8.0)
    assert len(lines) == 8000      # one line per update here (each update is >= report_s later)
    assert 'sim-s per wall-s' in lines[-1] and '(100 %)' in lines[-1]
    assert dog.rate() == pytest.approx(0.001 / 60.0)


def test_a_run_that_stops_advancing_is_named_stalled():
    clock = FakeClock()
    dog = ProgressWatchdog('stops', 8.0, stall_s=90.0, clock=clock)
    for k in range(1, 50):
        clock.now = 0.5 * k
        dog.update(0.01 * k)
    last = dog.sim_time
    clock.now += 89.0
    dog.update(last)              # the same sim time again is no progress, but not yet too long
    clock.now += 2.0
    with pytest.raises(DriverStalled, match=r'stuck at 0\.490 s of 8\.000 s for 91 s') as err:
        dog.update(last)
    assert err.value.sim_time == pytest.approx(last)


def test_a_run_that_never_starts_is_named_stalled_without_a_sim_time():
    clock = FakeClock()
    dog = ProgressWatchdog('never', 8.0, start_s=300.0, clock=clock)
    clock.now = 299.0
    dog.update(None)
    clock.now = 301.0
    with pytest.raises(DriverStalled, match='no sample in 300 s') as err:
        dog.update(None)
    assert err.value.sim_time is None


def test_a_sim_time_going_back_is_no_progress():
    clock = FakeClock()
    dog = ProgressWatchdog('back', 8.0, stall_s=10.0, clock=clock)
    dog.update(1.0)
    clock.now = 11.0
    with pytest.raises(DriverStalled):
        dog.update(0.5)


def test_timeouts_must_be_positive():
    with pytest.raises(ValueError):
        ProgressWatchdog('bad', 1.0, stall_s=0.0)
