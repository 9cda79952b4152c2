"""The reference carried past its stamp: exact at constant acceleration, close on a smooth swing."""

import numpy as np
import pytest

from juggler_control.reference_extrapolation import extrapolate_reference


def test_constant_acceleration_is_carried_exactly():
    q0, qd0 = np.array([0.1, -1.2, 0.3]), np.array([2.0, -0.5, 0.0])
    qdd = np.array([-9.0, 4.0, 1.0])
    for dt in (0.0, 0.002, 0.017, 0.05):
        q, qd, a = extrapolate_reference((q0, qd0, qdd), dt)
        np.testing.assert_allclose(q, q0 + qd0 * dt + 0.5 * qdd * dt**2, rtol=0, atol=1e-15)
        np.testing.assert_allclose(qd, qd0 + qdd * dt, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(a, qdd)


def test_a_smooth_swing_is_predicted_far_better_than_a_hold():
    # a paddle-like swing, q = A sin(w t), 2.5 Hz: 20 ms past the newest reference
    amp, w, t0, dt = 0.6, 2 * np.pi * 2.5, 0.31, 0.020
    ref = (np.array([amp * np.sin(w * t0)]), np.array([amp * w * np.cos(w * t0)]),
           np.array([-amp * w * w * np.sin(w * t0)]))
    truth = amp * np.sin(w * (t0 + dt))
    q, qd, _ = extrapolate_reference(ref, dt)
    jerk_bound = amp * w**3 * dt**3 / 6
    assert abs(q[0] - truth) <= jerk_bound
    assert abs(q[0] - truth) < 0.05 * abs(ref[0][0] - truth)       # the hold's error
    assert abs(qd[0] - amp * w * np.cos(w * (t0 + dt))) <= amp * w**3 * dt**2 / 2


@pytest.mark.parametrize('dt', [-0.001, float('nan'), float('inf')])
def test_a_time_before_the_reference_is_refused(dt):
    zero = np.zeros(3)
    with pytest.raises(ValueError, match='dt must be'):
        extrapolate_reference((zero, zero, zero), dt)
