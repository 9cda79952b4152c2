"""The batched Kalman steps use the shared flight and impact models
(juggler_interfaces.ballistics)."""

from __future__ import annotations

import numpy as np

from juggler_interfaces.ballistics import impact_velocity, predict_ball
from juggler_vision import flight_batch


def test_batched_flight_is_predict_ball_per_candidate() -> None:
    rng = np.random.default_rng(0)
    x, s = rng.normal(size=(5, 6)), rng.uniform(0.0, 0.05, size=5)
    p = np.repeat(np.eye(6)[None], 5, axis=0)
    xs, _ = flight_batch.predict(x, p, s, 1e-5)
    expected = np.array([predict_ball(x[k], float(s[k])) for k in range(5)])
    np.testing.assert_array_equal(xs, expected)


def test_batched_restitution_is_eq3_per_candidate() -> None:
    """restitution_jump's velocities are impact_velocity's (eq. 3), its covariance M P M^T with
    M = I - (1 + e) n n^T written out here."""
    rng = np.random.default_rng(1)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    e, u_n = 0.8, 1.7
    x = rng.normal(size=(4, 6))
    a = rng.normal(size=(4, 6, 6))
    p = a @ a.transpose(0, 2, 1)
    xs, ps = flight_batch.restitution_jump(x, p, n, e, u_n, 0.0)
    np.testing.assert_array_equal(xs[:, 3:], impact_velocity(x[:, 3:], u_n * n, n, e))
    np.testing.assert_array_equal(xs[:, :3], x[:, :3])
    for k in range(4):
        np.testing.assert_allclose(xs[k, 3:], impact_velocity(x[k, 3:], u_n * n, n, e), atol=1e-14)
    m = np.eye(6)
    m[3:, 3:] -= (1 + e) * np.outer(n, n)
    np.testing.assert_allclose(ps, m @ p @ m.T, rtol=1e-12, atol=1e-12)
