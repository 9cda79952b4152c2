"""Observer on synthetic eq. (2)/(3) juggles through a plausible stereo rig (seeded, 0.5 px)."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_vision.ball_filter import BallFilter, FilterConfig, flight_transition
from juggler_vision.ball_observer import BallTracker, Measurement, TrackerConfig, TrackStatus
from juggler_vision.synthetic import bouncing_ball, make_rig, noisy_measurements

FPS = 60.0
SIGMA_PX = 0.5


def run_juggle(seed: int, duration: float = 6.0, drop: float = 0.0, v0=(0.05, -0.03, 0.0)):
    rig = make_rig()[0]
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, duration, 1.0 / FPS)
    truth = bouncing_ball(np.array([0.0, 0.0, 0.8]), np.array(v0), times)
    meas = noisy_measurements(rig, truth.position, SIGMA_PX, rng)
    dropped = rng.random(len(times)) < drop
    tracker = BallTracker()
    est = []
    for k, t in enumerate(times):
        tracker.update(t, [] if dropped[k] else [meas[k]])
        est.append(tracker.states_at(t))
    return truth, est, dropped


def since_impact(truth, t: float) -> float:
    past = [ti for ti in truth.impact_times if ti <= t]
    return t - past[-1] if past else np.inf


def test_flight_transition_is_eq2_exact():
    """A_s, a_s of eq. (2) reproduce the closed-form parabola, forward and backward."""
    x0 = np.array([0.1, -0.2, 0.5, 0.3, 0.2, 2.0])
    for s in (0.37, -0.21):
        a, b = flight_transition(s)
        x = a @ x0 + b
        np.testing.assert_allclose(
            x[:3], x0[:3] + s * x0[3:] + 0.5 * s * s * np.array([0, 0, -9.81])
        )
        np.testing.assert_allclose(x[3:], x0[3:] + s * np.array([0, 0, -9.81]))


def test_in_flight_accuracy():
    """In flight, after the first bounce: velocity RMS <= 2 cm/s (3-D); position RMS <= 2 mm on
    the image-plane axes x, z and <= 4 mm on the depth axis y.

    The rig's depth noise is 12 mm per frame (Z^2 sigma_d / (f B) at 2 m, 0.4 m, 600 px), so a
    2 mm depth RMS needs ~150 frames of memory: the tangential velocity is carried through the
    impacts (eq. 3 changes only the normal one), but the run average still includes the early
    flights. Excluded: the first flight (convergence from rest) and the 3 frames after each
    impact (the re-fit; tested separately).
    """
    e_p, e_v = [], []
    for seed in range(3):
        truth, est, _ = run_juggle(seed)
        for k, t in enumerate(truth.t):
            if t < truth.impact_times[0] or since_impact(truth, t) < 3.5 / FPS:
                continue
            (s,) = est[k]
            e_p.append(s.position - truth.position[k])
            e_v.append(s.velocity - truth.velocity[k])
    rms_p = np.sqrt(np.mean(np.square(e_p), axis=0))
    rms_v = np.sqrt(np.mean(np.sum(np.square(e_v), axis=1)))
    print(
        f"in-flight RMS: position x y z {np.round(1e3 * rms_p, 2)} mm, velocity {1e2 * rms_v:.2f} "
        f"cm/s"
    )
    assert rms_p[0] <= 2e-3 and rms_p[2] <= 2e-3
    assert rms_p[1] <= 4e-3
    assert rms_v <= 2e-2


def test_post_impact_velocity():
    """Velocity error after 3 and after 5 post-impact frames, over many impacts."""
    err3, err5 = [], []
    for seed in range(6):
        truth, est, _ = run_juggle(seed)
        for ti in truth.impact_times:
            ks = np.nonzero(truth.t > ti)[0]
            if len(ks) < 5:
                continue
            for n, errs in ((3, err3), (5, err5)):
                k = ks[n - 1]
                (s,) = est[k]
                errs.append(np.linalg.norm(s.velocity - truth.velocity[k]))
    rms3, rms5 = np.sqrt(np.mean(np.square(err3))), np.sqrt(np.mean(np.square(err5)))
    print(
        f"post-impact |dv|: 3 frames RMS {1e2 * rms3:.1f} cm/s (median "
        f"{1e2 * np.median(err3):.1f}), "
        f"5 frames RMS {1e2 * rms5:.1f} cm/s, n={len(err3)}"
    )
    assert np.median(err3) < 0.05
    assert rms3 < 0.08
    assert rms5 < 0.05


def test_impacts_detected_once_each():
    truth, _, _ = run_juggle(seed=11)
    tracker = BallTracker()
    rig = make_rig()[0]
    meas = noisy_measurements(rig, truth.position, SIGMA_PX, np.random.default_rng(11))
    found = []
    for k, t in enumerate(truth.t):
        found += [imp.time for _, imp in tracker.update(t, [meas[k]]).impacts]
    assert len(found) == len([ti for ti in truth.impact_times if ti < truth.t[-6]])
    np.testing.assert_allclose(found, truth.impact_times[: len(found)], atol=3e-3)


def test_dropped_frames_keep_the_track():
    """10 % dropped frames: one track, never lost, the same id throughout."""
    truth, est, dropped = run_juggle(seed=5, drop=0.1)
    assert dropped.sum() > 0.05 * len(dropped)
    ids = {s.id for states in est[5:] for s in states}
    assert ids == {0}
    assert all(len(states) == 1 for states in est[5:])
    coasting = [est[k][0].status for k in range(5, len(est)) if dropped[k]]
    assert all(st == TrackStatus.COASTING for st in coasting)


def test_crossing_balls_keep_ids():
    """Two balls whose images cross (different depths, same height) keep their identities."""
    rig = make_rig()[0]
    rng = np.random.default_rng(3)
    times = np.arange(0.0, 1.0, 1.0 / FPS)
    a = bouncing_ball(np.array([-0.4, 0.1, 0.9]), np.array([0.8, 0.0, 1.0]), times, paddle_z=-5.0)
    b = bouncing_ball(np.array([0.4, -0.1, 0.9]), np.array([-0.8, 0.0, 1.0]), times, paddle_z=-5.0)
    ma, mb = (
        noisy_measurements(rig, a.position, SIGMA_PX, rng),
        noisy_measurements(rig, b.position, SIGMA_PX, rng),
    )
    tracker = BallTracker()
    id_of = {}
    for k, t in enumerate(times):
        order = [ma[k], mb[k]] if k % 2 else [mb[k], ma[k]]  # measurement order carries no identity
        tracker.update(t, order)
        states = tracker.states_at(t)
        if len(states) < 2:
            continue
        for s in states:
            who = (
                "a"
                if np.linalg.norm(s.position - a.position[k])
                < np.linalg.norm(s.position - b.position[k])
                else "b"
            )
            id_of.setdefault(s.id, who)
            assert id_of[s.id] == who, f'track {s.id} swapped at t={t:.3f}'
    assert sorted(id_of.values()) == ['a', 'b']


def test_latency_correction_predicts_forward():
    """states_at(t) carries the last measured state forward by eq. (2)."""
    truth, _, _ = run_juggle(seed=2, duration=0.3)
    rig = make_rig()[0]
    meas = noisy_measurements(rig, truth.position, SIGMA_PX, np.random.default_rng(2))
    tracker = BallTracker()
    for k, t in enumerate(truth.t[:15]):
        tracker.update(t, [meas[k]])
    (s,) = tracker.states_at(truth.t[14] + 0.02)
    full = bouncing_ball(
        np.array([0.0, 0.0, 0.8]), np.array([0.05, -0.03, 0.0]), np.array([0.0, truth.t[14] + 0.02])
    )
    assert np.linalg.norm(s.position - full.position[1]) < 0.01
    assert s.last_measurement_time == truth.t[14]


def test_track_death_after_max_unseen():
    tracker = BallTracker(TrackerConfig(max_unseen=0.3))
    cov = 1e-6 * np.eye(3)
    for k in range(5):
        tracker.update(
            k / FPS,
            [Measurement(np.array([0.0, 0.0, 1.0]) + [0, 0, -0.5 * 9.81 * (k / FPS) ** 2], cov)],
        )
    assert len(tracker.states_at(5 / FPS)) == 1
    died = []
    for k in range(5, 40):
        died += tracker.update(k / FPS, []).died
    assert len(died) == 1 and died[0][0] == 0 and 'unseen' in died[0][1]
    assert tracker.states_at(40 / FPS) == []


def test_out_of_order_frames_rejected():
    tracker = BallTracker()
    assert tracker.update(1.0, []).rejected_frame is None
    rep = tracker.update(0.5, [])
    assert rep.rejected_frame is not None and 'time order' in rep.rejected_frame
    assert tracker.update(1.0, []).rejected_frame is not None


def test_bad_measurement_rejected_with_reason():
    rep = BallTracker().update(
        0.0, [(np.array([np.nan, 0, 0]), np.eye(3)), (np.zeros(2), np.eye(3))]
    )
    assert [j for j, _ in rep.rejected] == [0, 1]


def test_birth_needs_consistent_measurements():
    tracker = BallTracker()
    cov = 1e-6 * np.eye(3)
    rng = np.random.default_rng(0)
    for k in range(6):  # scattered clutter: never consistent, never born
        tracker.update(k / FPS, [Measurement(rng.uniform(-1, 1, 3), cov)])
        assert tracker.states_at(k / FPS) == []
    for k in range(6, 10):  # tentative clutter tracks time out
        tracker.update(k / FPS, [])
    for k in range(10, 13):  # a falling ball: consistent with eq. (2), born on the third hit
        s = (k - 10) / FPS
        rep = tracker.update(
            k / FPS, [Measurement(np.array([0.0, 0.0, 1.0 - 0.5 * 9.81 * s * s]), cov)]
        )
        assert rep.born == ([0] if k == 12 else [])


def test_filter_covariance_is_consistent():
    """NEES of the in-flight state averages ~6 (6 dof) over seeds: the covariance is honest."""
    nees = []
    for seed in range(4):
        truth, est, _ = run_juggle(seed, duration=3.0)
        for k, t in enumerate(truth.t):
            if t < truth.impact_times[0] or since_impact(truth, t) < 5.5 / FPS:
                continue
            (s,) = est[k]
            e = np.concatenate([s.position - truth.position[k], s.velocity - truth.velocity[k]])
            nees.append(e @ np.linalg.solve(s.covariance, e))
    print(f'mean NEES {np.mean(nees):.2f} (6 expected)')
    assert 3.0 < np.mean(nees) < 12.0


def test_filter_rejects_past_measurement():
    f = BallFilter(1.0, np.zeros(3), np.eye(3) * 1e-6, FilterConfig())
    with pytest.raises(ValueError, match='not after'):
        f.update(0.9, np.zeros(3), np.eye(3) * 1e-6)
