"""The impact time from the striker's joint states: contact finding and the re-fit it anchors.

Synthetic known answers: a tilted paddle plane moving along its normal at U (one "joint": its
offset), a ball falling onto it from an apex, eq. (3) at the contact, positions at 60 Hz with
isotropic 1.5 mm noise (the rig's vertical noise, as test_impact_information.py). The velocity
turns a uniformly random 0..1 ms after the touch, as in the simulator, whose 1 ms physics step
resolves the contact at the first step after it (docs/results.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from juggler_description.robot_models import home_pose
from juggler_description.striker_surface import buehgler_paddle, striker_model, wall
from juggler_vision.ball_filter import DEFAULT_CONTACTS, BallFilter, FilterConfig, ImpactHypothesis
from juggler_vision.striker_contact import BALL_RADIUS, JointHistory, StrikerContact

G = 9.81
FPS = 60.0
SIGMA = 1.5e-3
NORMAL = np.array([0.05, -0.03, 1.0]) / np.linalg.norm([0.05, -0.03, 1.0])
AXES = np.linalg.svd(NORMAL[None])[2][1:].T
U = 0.4  # m/s, the paddle's speed along its normal at the impact
ALPHA = 0.8


@dataclass(frozen=True)
class Plane:
    name: str
    point: np.ndarray
    normal: np.ndarray
    axes: np.ndarray
    half_size: tuple[float, float]


def moving_paddle(q) -> Plane:
    """Face through q[0] * n with normal n: q[0] is the plane's offset along n."""
    return Plane('paddle', q[0] * NORMAL, NORMAL, AXES, (0.2, 0.1))


def struck_flight(
    rng, delay_max: float, frames_after: int = 5, first_frame_after: float | None = None
):
    """Frame times, true positions and velocities, and the turn time of one paddle impact.

    first_frame_after: the first post-impact frame this long (s) after the turn (else uniform).
    """
    g = np.array([0.0, 0.0, -G])
    p0, v0 = np.array([0.01, 0.02, 0.55 + BALL_RADIUS]), np.array([0.05, -0.03, 0.0])
    # touch: n . b(t) - R = U t (the plane's offset), a quadratic in t
    a, b, c = 0.5 * G * NORMAL[2], U - NORMAL @ v0, -(NORMAL @ p0 - BALL_RADIUS)
    t_touch = (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)
    t_i = t_touch + rng.uniform(0.0, delay_max)
    p_i, v_i = p0 + v0 * t_i + 0.5 * g * t_i**2, v0 + g * t_i
    v_plus = v_i + (1 + ALPHA) * NORMAL * (NORMAL @ (U * NORMAL - v_i))  # eq. (3)
    phase = (
        rng.uniform(0.0, 1.0 / FPS) if first_frame_after is None else 1.0 / FPS - first_frame_after
    )
    times = t_i - phase + np.arange(-39, frames_after + 1) / FPS
    times = times[times > 0.0]
    s = times - t_i
    before = s <= 0.0
    pos = np.where(before[:, None], p0 + np.outer(times, v0) + 0.5 * np.outer(times**2, g),
                   p_i + np.outer(s, v_plus) + 0.5 * np.outer(s**2, g))
    vel = np.where(before[:, None], v0 + np.outer(times, g), v_plus + np.outer(s, g))
    return times, pos, vel, t_touch, t_i


def paddle_finder(t_end: float) -> StrikerContact:
    finder = StrikerContact(moving_paddle, 1)
    for t in np.arange(0.0, t_end + 0.01, 0.002):  # 500 Hz joint states
        finder.add_joint_state(float(t), [U * t])
    return finder


def post_impact_errors(seed: int, impacts: int, use_striker: bool, delay_max: float = 1e-3,
                       cfg: FilterConfig = FilterConfig(), hypotheses: list[str] | None = None):
    """Velocity error (3,) after 1..5 post-impact frames; `hypotheses` gets each impact's
    committed hypothesis ('' if none committed)."""
    rng = np.random.default_rng(seed)
    out: dict[int, list[np.ndarray]] = {n: [] for n in (1, 2, 3, 4, 5)}
    cov = SIGMA**2 * np.eye(3)
    for _ in range(impacts):
        times, pos, vel, _, t_i = struck_flight(rng, delay_max)
        z = pos + rng.normal(0.0, SIGMA, pos.shape)
        finder = paddle_finder(times[-1]) if use_striker else None
        f = BallFilter(times[0], z[0], cov, cfg)
        for k in range(1, len(times)):
            f.update(times[k], z[k], cov, finder)
            n = int(np.sum(times[: k + 1] > t_i))
            if n in out:
                out[n].append(f.x[3:] - vel[k])
        if hypotheses is not None:
            hypotheses.append(f.impacts[-1].hypothesis if f.impacts else '')
    return {n: np.array(e) for n, e in out.items()}


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


def test_contact_time_of_a_moving_paddle():
    """first_contact finds the touch of the true pre-impact flight to microseconds."""
    rng = np.random.default_rng(1)
    for _ in range(5):
        times, pos, vel, t_touch, _ = struck_flight(rng, 0.0)
        x0 = np.concatenate([pos[0], vel[0]])
        c = paddle_finder(times[-1]).first_contact(x0, times[0], times[0], times[-1])
        assert c is not None and c.surface == 'paddle'
        assert abs(c.time - t_touch) < 5e-6
        np.testing.assert_allclose(c.normal, NORMAL)
        # the ball centre is one radius off the face; the gap closes at U + |n . v|
        assert abs(NORMAL @ c.position - U * c.time - BALL_RADIUS) < 1e-5
        assert c.closing_speed == pytest.approx(
            U - NORMAL @ (vel[0] + np.array([0, 0, -G]) * (c.time - times[0])), abs=5e-3
        )


def test_no_contact_beside_the_paddle_or_without_joint_states():
    rng = np.random.default_rng(2)
    times, pos, vel, _, _ = struck_flight(rng, 0.0)
    x0 = np.concatenate([pos[0] + 0.5 * AXES[:, 0], vel[0]])  # 0.5 m off a 0.2 m half-width
    assert paddle_finder(times[-1]).first_contact(x0, times[0], times[0], times[-1]) is None
    x0 = np.concatenate([pos[0], vel[0]])
    assert StrikerContact(moving_paddle, 1).first_contact(x0, times[0], times[0], times[-1]) is None


def test_wall_contact_in_closed_form():
    finder = StrikerContact(lambda q: moving_paddle([-5.0]), 1, static=(wall(),))
    for t in (0.0, 1.0):
        finder.add_joint_state(t, [0.0])
    l = wall().point[0]
    x0 = np.array([l - 0.5, 0.0, 1.0, 2.0, 0.0, 1.0])  # reaches x = l - R at t = 0.24 s
    c = finder.first_contact(x0, 0.0, 0.0, 1.0)
    assert c is not None and c.surface == 'wall'
    assert c.time == pytest.approx((0.5 - BALL_RADIUS) / 2.0)
    assert c.closing_speed == pytest.approx(2.0)


def test_joint_history_ring_buffer():
    h = JointHistory(2, capacity=8)
    for k in range(20):
        h.append(0.002 * k, [k, -k])
    h.append(0.002 * 19, [0, 0])  # a repeated tick is ignored
    assert len(h) == 8
    ts, qs = h.span(0.0255, 0.031)
    np.testing.assert_allclose(ts, 0.002 * np.arange(12, 17))
    np.testing.assert_allclose(qs[:, 0], np.arange(12, 17))
    assert len(h.span(0.0, 0.03)[0]) == 0  # older than the buffer


def test_joint_history_extrapolates_at_the_last_velocity():
    h = JointHistory(2, capacity=8)
    for k in range(6):
        h.append(0.002 * k, [3.0 * 0.002 * k, 1.0])
    ts, qs = h.span_ahead(0.004, 0.0175, horizon=0.05)
    np.testing.assert_allclose(ts, 0.002 * np.arange(2, 10))      # ticks 2..5, then 6..9 ahead
    np.testing.assert_allclose(qs[:, 0], 3.0 * ts)
    np.testing.assert_allclose(qs[:, 1], 1.0)
    assert h.span_ahead(0.004, 0.03, horizon=0.004)[0][-1] == pytest.approx(
        0.014
    )  # horizon caps it
    np.testing.assert_allclose(
        h.span_ahead(0.004, 0.0175, horizon=0.0)[0], h.span(0.004, 0.0175)[0]
    )
    ts, qs = h.span_ahead(0.013, 0.0175, horizon=0.05)  # all of it past the newest tick (0.010)
    np.testing.assert_allclose(ts, 0.002 * np.arange(5, 10))
    np.testing.assert_allclose(qs[:, 0], 3.0 * ts)
    assert len(h.span_ahead(0.013, 0.0175, horizon=0.002)[0]) == 0  # ends too long before lo


def test_published_state_is_carried_through_the_predicted_impact():
    """The latency correction across an impact: a state whose last frame is before the touch,
    asked for 5..20 ms after it, by eq. (3) at the predicted contact; the joint states end 20 ms
    before the asked time (lockstep: the observer is vision_delay behind), so the paddle is
    extrapolated. Without the finder the ball flies on through the paddle."""
    rng = np.random.default_rng(5)
    cov = SIGMA**2 * np.eye(3)
    with_f, without = [], []
    for _ in range(20):
        times, pos, vel, t_touch, t_i = struck_flight(rng, 1e-3)
        z = pos + rng.normal(0.0, SIGMA, pos.shape)
        f = BallFilter(times[0], z[0], cov)
        k_last = int(np.argmax(times > t_i)) - 1              # the last pre-impact frame
        for k in range(1, k_last + 1):
            f.update(times[k], z[k], cov)
        t_ask = t_i + rng.uniform(0.005, 0.02)
        finder = paddle_finder(t_ask - 0.03)                   # ticks up to t_ask - 0.02
        s = t_ask - t_i
        v_true = vel[k_last + 1] + np.array([0.0, 0.0, -G]) * (s - (times[k_last + 1] - t_i))
        with_f.append(f.predict_through(t_ask, finder, horizon=0.05)[0][3:] - v_true)
        without.append(f.predict(t_ask)[0][3:] - v_true)
    assert rms(np.array(without)) > 4.0                      # m/s: the whole jump
    assert rms(np.array(with_f)) < 0.05                      # the restitution prior's size
    # joint states ending before the touch and no horizon: no contact found, eq. (2) alone
    early = paddle_finder(t_touch - 0.015)                    # ticks up to 5 ms before the touch
    np.testing.assert_allclose(f.predict_through(t_ask, early, horizon=0.0)[0], f.predict(t_ask)[0])
    assert np.linalg.norm(f.predict_through(t_ask, early, horizon=0.05)[0][3:] - v_true) < 0.1


def test_striker_surfaces_from_the_controller_datasheets():
    s = buehgler_paddle(np.array([0.0, -np.pi / 2, 0.0]))  # paddle level, facing up
    np.testing.assert_allclose(s.normal, [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(s.point, [-0.45, 0.12, 0.05], atol=1e-12)  # the MJCF's paddle_center
    assert s.half_size == pytest.approx((0.10, 0.20))
    m = striker_model('wall_arm')
    assert m.joint_names == ('joint1', 'joint2', 'joint3', 'joint5', 'joint6')
    r = m.surface(np.array(home_pose('wall_arm')))  # the home keyframe: racket level
    assert r.normal[2] > 0.999 and r.half_size == pytest.approx((0.075, 0.075))
    assert r.point[2] == pytest.approx(
        0.35 - BALL_RADIUS, abs=1e-3
    )  # a resting ball's centre at p_h
    assert [s.name for s in m.static] == ['wall']
    with pytest.raises(ValueError, match='unknown robot'):
        striker_model('nope')


def test_striker_prior_beats_the_vision_only_bound():
    """Post-impact velocity error after n frames with the contact prior and without (vision only).

    Without: the free-fit bound (test_impact_information.py) plus the tangential error the tilted
    face adds. With: the impact point anchors the post-impact line, and eq. (3)'s restitution
    predicts the normal speed (the default config; test_restitution_prior.py compares with the
    anchor alone, which the 0..1 ms turn delay, 1.9 mm at the anchor, leaves at ~5.9 cm/s).
    """
    with_s = post_impact_errors(7, 100, True)
    without = post_impact_errors(7, 100, False)
    for n in (2, 3, 4, 5):
        print(f'{n} frames: |dv| RMS {1e2 * rms(with_s[n]):.2f} cm/s with the striker contact, '
              f'{1e2 * rms(without[n]):.2f} vision only')
    assert rms(with_s[3]) < 0.065 and rms(without[3]) > 0.08
    assert rms(with_s[3]) < 0.75 * rms(without[3])
    for n in (2, 4, 5):
        assert rms(with_s[n]) < rms(without[n])


def test_tangential_velocity_carries_through_the_contact():
    """Eq. (3) changes only the normal velocity: with the contact's normal known, the tangential
    velocity after the impact is the pre-impact flight's (39 frames of it), not a fit of the
    few post-impact frames. A 20 mm/s tangential jump prior throws that away."""
    def tangential(e: np.ndarray) -> float:
        return rms(e - np.outer(e @ NORMAL, NORMAL))

    wide = FilterConfig(
        contact_hypotheses=(
            ImpactHypothesis("contact_e3", None, 0.0, 0.02, 0.4, restitution_law=True),
            *DEFAULT_CONTACTS[1:],
        )
    )
    tight, loose = post_impact_errors(11, 40, True), post_impact_errors(11, 40, True, cfg=wide)
    for n in (3, 5):
        assert tangential(tight[n]) < 0.7e-2           # m/s (0.47 / 0.41 cm/s measured)
        assert tangential(tight[n]) < 0.5 * tangential(loose[n])


def test_frame_just_after_the_turn_opens_the_refit():
    """A frame 1..2 ms after the turn is only jump x delay (6..12 mm) off the pre-impact
    flight, often inside the innovation gate: without the joint states the state after it then
    keeps the pre-impact velocity (off by the whole ~6 m/s jump); with them the predicted
    contact opens the re-fit. (Within ~0.8 ms of the turn the frame cannot tell which side of
    it it is, and is taken as flight: the next one flags.)"""
    rng = np.random.default_rng(7)
    cov = SIGMA**2 * np.eye(3)
    errs: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(20):
        delay = rng.uniform(1e-3, 2e-3)
        times, pos, vel, _, t_i = struck_flight(rng, 1e-3, first_frame_after=delay)
        z = pos + rng.normal(0.0, SIGMA, pos.shape)
        k_first = int(np.argmax(times > t_i))
        for use_striker in (True, False):
            finder = paddle_finder(times[-1]) if use_striker else None
            f = BallFilter(times[0], z[0], cov)
            for k in range(1, k_first + 1):
                f.update(times[k], z[k], cov, finder)
            # the published state (a frame on the face is left out, the state carried
            # through the contact by eq. 3)
            v = f.predict_through(times[k_first], finder)[0][3:]
            errs[use_striker].append(float(np.linalg.norm(v - vel[k_first])))
    assert np.sum(np.array(errs[False]) > 3.0) >= 5  # m/s: the jump, not seen
    assert max(errs[True]) < 2.0 and np.sqrt(np.mean(np.square(errs[True]))) < 0.5


def test_wrong_contact_falls_back_on_vision():
    """A face that is not where the ball turned (5 cm off): the vision-only hypotheses win."""
    rng = np.random.default_rng(3)
    cov = SIGMA**2 * np.eye(3)
    errs = []
    for _ in range(20):
        times, pos, vel, _, t_i = struck_flight(rng, 1e-3)
        z = pos + rng.normal(0.0, SIGMA, pos.shape)
        finder = StrikerContact(lambda q: moving_paddle([q[0] + 0.05]), 1)
        for t in np.arange(0.0, times[-1] + 0.01, 0.002):
            finder.add_joint_state(float(t), [U * t])
        f = BallFilter(times[0], z[0], cov)
        for k in range(1, len(times)):
            f.update(times[k], z[k], cov, finder)
            if int(np.sum(times[: k + 1] > t_i)) == 5:
                errs.append(f.x[3:] - vel[k])
        assert f.impacts and not f.impacts[-1].hypothesis.startswith('contact')
    assert rms(np.array(errs)) < 0.06
