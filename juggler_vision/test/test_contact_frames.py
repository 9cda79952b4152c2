"""Frames exposed across or during an impact (issue 12): known answers, no ROS.

The paddle impacts of test_striker_contact.py (a tilted face moving at U along its normal,
eq. (3) with e = 0.8, the turn 0..1 ms after the touch), seen at 60 Hz by the synthetic rectified
rig (synthetic.make_rig, 0.3 px noise), each camera's image drawn from the ball at its own
exposure time. A frame whose two exposures straddle the turn, or one exposed while the ball is
on the face, is neither a point of the flight before the impact nor of the one after; fitted as
one, the published states of the next frame period were metres per second off.
"""

from __future__ import annotations

import numpy as np
from test_striker_contact import ALPHA, NORMAL, G, U, paddle_finder

from juggler_vision import flight_batch
from juggler_vision.ball_filter import BallFilter
from juggler_vision.kalman_flight import Record, camera_sensitivities
from juggler_vision.striker_contact import BALL_RADIUS
from juggler_vision.synthetic import make_rig

FPS = 60.0
PIXEL_SIGMA = 0.3
RIG = make_rig()[0]
_G = np.array([0.0, 0.0, -G])
P0, V0 = np.array([0.01, 0.02, 0.55 + BALL_RADIUS]), np.array([0.05, -0.03, 0.0])


def touch_time() -> float:
    """When the ball (dropped from P0 with V0) touches the face: a quadratic in t."""
    a, b, c = 0.5 * G * NORMAL[2], U - NORMAL @ V0, -(NORMAL @ P0 - BALL_RADIUS)
    return float((-b + np.sqrt(b * b - 4 * a * c)) / (2 * a))


def truth(t: float, t_turn: float) -> tuple[np.ndarray, np.ndarray]:
    """Ball position and velocity at t, eq. (3) at t_turn."""
    if t <= t_turn:
        return P0 + V0 * t + 0.5 * _G * t * t, V0 + _G * t
    p_i, v_i = P0 + V0 * t_turn + 0.5 * _G * t_turn**2, V0 + _G * t_turn
    v_plus = v_i + (1 + ALPHA) * NORMAL * (NORMAL @ (U * NORMAL - v_i))
    s = t - t_turn
    return p_i + v_plus * s + 0.5 * _G * s * s, v_plus + _G * s


def frame(rng, t: float, offset: float, t_turn: float):
    """(z, covariance, B, exposures) of the frame stamped t, left offset/2 early, right late."""
    t_l, t_r = t - offset / 2, t + offset / 2
    uv_l = RIG.project(truth(t_l, t_turn)[0])[0] + rng.normal(0.0, PIXEL_SIGMA, 2)
    uv_r = RIG.project(truth(t_r, t_turn)[0])[1] + rng.normal(0.0, PIXEL_SIGMA, 2)
    sp = RIG.triangulate(uv_l, uv_r, PIXEL_SIGMA)
    if offset == 0.0:
        return sp.position, sp.covariance, None, None
    return (sp.position, sp.covariance, RIG.velocity_sensitivity(sp.position, t_l - t, t_r - t),
            (t_l, t_r))


def published_error(rng, t_turn: float, t_frame: float, offset: float) -> tuple[float, bool]:
    """|velocity error| of the state published half a frame after the frame stamped t_frame
    (the frames before it: the pre-impact flight), and whether the filter left it out."""
    times = t_frame + np.arange(-39, 1) / FPS
    times = times[times > 0.0]
    finder = paddle_finder(times[-1])
    f = None
    for t in times:
        z, r, b, exposures = frame(rng, float(t), offset, t_turn)
        if f is None:
            f = BallFilter(float(t), z, r)
            continue
        res = f.update(float(t), z, r, finder, b, exposures)
    t_pub = times[-1] + 0.5 / FPS
    v = f.predict_through(t_pub, finder, 0.05)[0][3:]
    return float(np.linalg.norm(v - truth(t_pub, t_turn)[1])), res.in_contact


def test_a_frame_straddling_the_impact_is_left_out():
    """Cameras 4 ms apart, the turn between the two exposures: the velocity published after
    that frame is eq. (3)'s from the joint states, not the split frame fitted as one flight
    (at 97a97cf, before: 234 cm/s RMS, max 964, over these 40 impacts)."""
    rng = np.random.default_rng(0)
    errors, left_out = [], 0
    for _ in range(40):
        t_turn = touch_time() + rng.uniform(0.0, 1e-3)
        err, out = published_error(rng, t_turn, t_turn + rng.uniform(-2e-3, 2e-3), 4e-3)
        errors.append(err)
        left_out += out
    assert left_out == 40
    assert np.sqrt(np.mean(np.square(errors))) < 0.1, errors


def test_a_frame_on_the_face_is_left_out():
    """Synchronized cameras, the frame exposed between the touch and 1 ms after it, the turn
    anywhere in that millisecond (at 97a97cf, before: 34 cm/s RMS, max 152 over these 40: when
    the frame opened the re-fit, the contact hypotheses with a flat prior fitted their velocity
    to a frame ~0.5 ms after the turn)."""
    rng = np.random.default_rng(1)
    errors = []
    for _ in range(40):
        t_touch = touch_time()
        t_turn = t_touch + rng.uniform(0.0, 1e-3)
        err, out = published_error(rng, t_turn, t_touch + rng.uniform(0.0, 1e-3), 0.0)
        assert out
        errors.append(err)
    assert np.sqrt(np.mean(np.square(errors))) < 0.1, errors


def test_frames_clear_of_the_contact_are_kept():
    """A frame 2 ms or more after the contact, or one without a finder, is fitted as before."""
    rng = np.random.default_rng(2)
    t_turn = touch_time() + 0.5e-3
    assert not published_error(rng, t_turn, t_turn + 3e-3 + 2e-3, 4e-3)[1]
    f = BallFilter(0.0, P0, 1e-6 * np.eye(3))
    for t in (1 / FPS, 2 / FPS, 3 / FPS):
        z, r, b, exposures = frame(rng, t, 4e-3, t_turn)
        assert not f.update(t, z, r, None, b, exposures).in_contact


def test_split_frame_is_one_measurement_of_both_flights():
    """The triangulated point of a frame straddling the turn is B_l b(t_l) + B_r b(t_r) to
    first order (flight_batch.split_update, with B_l, B_r from B and the two offsets): its
    residual is ~0.1 mm, where either flight alone with z = p + B v misses by centimetres."""
    t_turn = 0.4
    t = t_turn + 0.5e-3
    z, _, b, exposures = frame(np.random.default_rng(0), t, 4e-3, t_turn)
    z_clean = RIG.triangulate(RIG.project(truth(exposures[0], t_turn)[0])[0],
                              RIG.project(truth(exposures[1], t_turn)[0])[1]).position
    rec = Record(t, z_clean, np.eye(3), np.zeros(6), np.eye(6), 0.0, b, exposures)
    b_l, b_r = camera_sensitivities(rec)
    np.testing.assert_allclose(b_l + b_r, np.eye(3), atol=1e-12)
    np.testing.assert_allclose((exposures[0] - t) * b_l + (exposures[1] - t) * b_r, b,
                               atol=1e-12)
    p_i, v_pre = P0 + V0 * t_turn + 0.5 * _G * t_turn**2, V0 + _G * t_turn
    v_post = truth(t_turn + 1e-9, t_turn)[1]
    x_pre, x_post = np.concatenate([p_i, v_pre])[None], np.concatenate([p_i, v_post])[None]
    zero = np.zeros((1, 6, 6))
    sigma = 1e-4

    def residual(ll: float) -> float:  # |y| from the log-likelihood with S = sigma^2 I
        return float(np.sqrt(sigma**2 * (-2.0 * ll - 3.0 * np.log(2.0 * np.pi * sigma**2))))

    _, _, ll = flight_batch.split_update(
        x_pre, zero, x_post, zero, zero, np.array([exposures[0] - t_turn]),
        np.array([exposures[1] - t_turn]), b_l, b_r, z_clean, sigma**2 * np.eye(3))
    assert residual(ll[0]) < 2e-4
    s = t - t_turn
    for v in (v_pre, v_post):  # either flight alone through the turn point, at t
        assert np.linalg.norm(z_clean - (p_i + v * s + 0.5 * _G * s * s + b @ (v + _G * s))) > 5e-3
