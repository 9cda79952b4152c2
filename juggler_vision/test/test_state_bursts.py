"""A frame's burst of published states: shared work, the numbers of one state at a time.

`BallTracker.states_over` (one contact search and one batched eq. (2) per track) must give, bit
for bit, what `states_at` gives tick by tick with nothing shared; `ContactSearch` must answer
every hi as a search of its own would, also where the gap does not close monotonically (the
bisection then finds different crossings for different hi); a new joint state must renew the
searches `StrikerContact` keeps.
"""

from __future__ import annotations

import numpy as np
from test_striker_contact import SIGMA, moving_paddle, paddle_finder, struck_flight

from juggler_vision.ball_filter import BallFilter
from juggler_vision.ball_observer import BallTracker, Measurement
from juggler_vision.kalman_flight import carry_many, flight_transition, process_noise
from juggler_vision.striker_contact import ContactSearch, StrikerContact


def test_carry_many_has_the_numbers_of_one_interval_at_a_time():
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = rng.normal(size=6)
        m = rng.normal(size=(6, 6))
        p = m @ m.T
        s = rng.uniform(-0.01, 0.05, size=13)
        xs, ps = carry_many(x, p, s, 1e-5)
        for k, sk in enumerate(s.tolist()):
            a, b = flight_transition(sk)
            assert np.array_equal(xs[k], a @ x + b)
            assert np.array_equal(ps[k], a @ p @ a.T + process_noise(sk, 1e-5))


def _tracker_before_the_touch(rng) -> tuple[BallTracker, float, float]:
    """A confirmed track fed the frames of a struck flight up to the last one before the turn;
    (tracker, that frame's time, the turn time)."""
    times, pos, _, _, t_i = struck_flight(rng, 1e-3)
    z = pos + rng.normal(0.0, SIGMA, pos.shape)
    cov = SIGMA**2 * np.eye(3)
    tracker = BallTracker()
    k_last = int(np.argmax(times > t_i)) - 1
    for k in range(k_last + 1):
        tracker.update(times[k], [Measurement(z[k], cov)])
    return tracker, float(times[k_last]), float(t_i)


def test_a_burst_has_the_states_of_each_tick_alone():
    """13 ticks across the predicted touch, the joint states ending 20 ms before the first (the
    paddle extrapolated, lockstep): states_over vs states_at per tick, each with a finder of
    its own (no search shared), bit for bit; the burst's later ticks are carried through."""
    rng = np.random.default_rng(5)
    through = 0
    for _ in range(10):
        tracker, t_last, t_i = _tracker_before_the_touch(rng)
        ticks = t_i - 0.012 + 0.002 * np.arange(13)
        burst = tracker.states_over(ticks, paddle_finder(ticks[0] - 0.03))
        for t, states in zip(ticks, burst):
            (alone,) = tracker.states_at(float(t), paddle_finder(ticks[0] - 0.03))
            (s,) = states
            for field in ('position', 'velocity', 'covariance'):
                assert np.array_equal(getattr(s, field), getattr(alone, field)), (t, field)
            assert (s.id, s.status, s.last_measurement_time) == (
                alone.id, alone.status, alone.last_measurement_time)
            (plain,) = tracker.states_at(float(t))
            through += bool(t > t_i + 0.002 and s.velocity[2] - plain.velocity[2] > 3.0)
    assert through >= 40  # m/s: eq. (3)'s jump in the burst's post-touch states


def test_the_search_answers_each_hi_as_its_own_search():
    """A face that moves to and fro across the flight (the gap changes sign several times):
    one ContactSearch asked for every hi, in random order, against a fresh search per hi."""
    finder = StrikerContact(moving_paddle, 1)
    for t in np.arange(0.0, 0.08, 0.002):
        finder.add_joint_state(float(t), [0.45 + 0.05 * np.sin(2 * np.pi * t / 0.02)])
    x = np.array([0.01, 0.02, 0.55, 0.05, -0.03, -0.5])
    rng = np.random.default_rng(1)
    for lo, horizon in ((0.0, 0.0), (0.003, 0.02), (0.07, 0.05)):
        shared = ContactSearch(finder, x, 0.0, lo, horizon)
        his = rng.permutation(np.linspace(lo - 0.005, 0.12, 150))
        found = set()
        for hi in his:
            a, b = shared.first(hi), ContactSearch(finder, x, 0.0, lo, horizon).first(hi)
            assert (a is None) == (b is None), hi
            if a is not None:
                assert a.time == b.time and np.array_equal(a.position, b.position)
                assert (a.closing_speed, a.surface_speed) == (b.closing_speed, b.surface_speed)
                found.add(a.time)
        if horizon == 0.0:
            assert len(found) >= 2  # the bisection finds different crossings for different hi


def test_a_new_joint_state_renews_the_kept_searches():
    """Joint states that end before the touch show no contact; once the ticks after it are
    in, the same question finds it (a search kept from before would still say none)."""
    rng = np.random.default_rng(2)
    times, pos, vel, t_touch, _ = struck_flight(rng, 0.0)
    x0 = np.concatenate([pos[0], vel[0]])
    finder = paddle_finder(t_touch - 0.015)
    assert finder.first_contact(x0, times[0], times[0], times[-1]) is None
    for t in np.arange(t_touch - 0.004, times[-1] + 0.01, 0.002):
        finder.add_joint_state(float(t), [0.4 * t])
    c = finder.first_contact(x0, times[0], times[0], times[-1])
    assert c is not None and abs(c.time - t_touch) < 5e-6


def test_predict_through_is_the_burst_of_one():
    rng = np.random.default_rng(3)
    times, pos, _, _, t_i = struck_flight(rng, 1e-3)
    cov = SIGMA**2 * np.eye(3)
    f = BallFilter(times[0], pos[0], cov)
    for k in range(1, int(np.argmax(times > t_i))):
        f.update(times[k], pos[k], cov)
    ts = t_i + np.array([-0.004, 0.004, 0.012])
    xs, ps = f.predict_over(ts, paddle_finder(t_i - 0.02), 0.05)
    for k, t in enumerate(ts):
        x, p = f.predict_through(float(t), paddle_finder(t_i - 0.02), 0.05)
        assert np.array_equal(x, xs[k]) and np.array_equal(p, ps[k])
