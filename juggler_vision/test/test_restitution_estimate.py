"""Restitution from positions and joint states, on a synthetic juggle with a known alpha: a ball
bouncing on the moving Buehgler paddle (eq. 3 with the face's velocity), seen at 60 Hz with 1 mm
noise, and on the static wall."""

import numpy as np
import pytest

from juggler_description.striker_surface import Surface, buehgler_paddle
from juggler_vision.restitution_estimate import (
    JointTrack,
    estimate_impacts,
    face_velocity,
    fit_parabola,
    summarize,
)

RADIUS = 0.02
G = np.array([0.0, 0.0, -9.81])


def paddle_joints(t):
    """Joint 2 swings the paddle (normal up at q2 = -pi/2); joints 1, 3 still."""
    q = np.zeros((len(t), 3))
    qd = np.zeros((len(t), 3))
    q[:, 1] = -0.5 * np.pi + 0.03 * np.sin(5.0 * t)
    qd[:, 1] = 0.15 * np.cos(5.0 * t)
    return q, qd


def bounce(alpha, duration=6.0, dt=1e-4, height=0.3, every=0.7):
    """A ball dropped ``height`` over the paddle centre every ``every`` seconds (a fresh drop: a
    passive paddle does not keep a ball going), impacts by eq. 3 against the moving face."""
    t = np.arange(0.0, duration, dt)
    q, qd = paddle_joints(t)
    out = []
    drop_every = int(round(every / dt))
    for k, tk in enumerate(t):
        if k % drop_every == 0:
            b, v = buehgler_paddle(q[k]).point + np.array([0.0, 0.0, height]), np.zeros(3)
        s = buehgler_paddle(q[k])
        gap = s.normal @ (b - s.point) - RADIUS
        if gap <= 0.0 and s.contains(b):
            vs = face_velocity(buehgler_paddle, q[k], qd[k], b - RADIUS * s.normal)
            vn = s.normal @ (v - vs)
            if vn < 0.0:
                v = v - (1.0 + alpha) * vn * s.normal
        out.append(b.copy())
        b, v = b + v * dt + 0.5 * G * dt * dt, v + G * dt
    return t, np.array(out), q, qd


def test_parabola_fit_is_exact_on_a_flight():
    t = np.linspace(0.0, 0.2, 12)
    p0, v0 = np.array([0.1, 0.2, 0.3]), np.array([0.5, -0.2, 2.0])
    p = p0 + np.outer(t - 0.1, v0) + 0.5 * np.outer((t - 0.1) ** 2, G)
    pe, ve = fit_parabola(t, p, 0.1)
    assert pe == pytest.approx(p0, abs=1e-12) and ve == pytest.approx(v0, abs=1e-12)


def test_paddle_restitution_from_noisy_60hz_positions():
    t, p, q, qd = bounce(0.75)
    camera = np.arange(0, len(t), int(round(1.0 / 60.0 / 1e-4)))
    rng = np.random.default_rng(0)
    seen = p[camera] + rng.normal(0.0, 0.001, (len(camera), 3))
    joints = np.arange(0, len(t), 20)   # 500 Hz joint states
    track = JointTrack(t[joints], q[joints], qd[joints])
    impacts = estimate_impacts(
        t[camera],
        seen,
        track,
        moving=[("paddle", buehgler_paddle)],
        radius=RADIUS,
        contact_gap=0.03,
    )
    assert len(impacts) >= 5
    (summary,) = summarize(impacts)
    assert summary.surface == 'paddle' and summary.impacts == len(impacts)
    assert summary.restitution == pytest.approx(0.75, abs=0.02)
    # Ignoring the face's motion would be wrong by far more: the estimate uses it.
    assert max(abs(i.approach_speed) for i in impacts) > 0


def test_static_wall_restitution():
    wall = Surface('wall', np.array([0.9, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]),
                   np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), (np.inf, np.inf))
    dt = 1e-4
    t = np.arange(0.0, 0.6, dt)
    b, v = np.array([0.5, 0.0, 1.0]), np.array([2.0, 0.1, 1.5])
    out = []
    for _ in t:
        if wall.normal @ (b - wall.point) - RADIUS <= 0.0 and wall.normal @ v < 0.0:
            v = v - (1.0 + 0.7) * (wall.normal @ v) * wall.normal
        out.append(b.copy())
        b, v = b + v * dt + 0.5 * G * dt * dt, v + G * dt
    camera = np.arange(0, len(t), 166)
    impacts = estimate_impacts(t[camera], np.array(out)[camera], None, static=[wall], radius=RADIUS,
                               contact_gap=0.05)
    assert len(impacts) == 1 and impacts[0].surface == 'wall'
    assert impacts[0].restitution == pytest.approx(0.7, abs=0.005)


def test_moving_faces_need_joint_states():
    with pytest.raises(ValueError, match='joint states'):
        estimate_impacts(
            np.arange(10.0), np.zeros((10, 3)), None, moving=[("paddle", buehgler_paddle)]
        )
