"""(T1) of juggler_control.apex_trim: the integral trim removes a constant impact bias, in closed
loop with the ideal paddle of eq. (3) (no ROS)."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_bringup.harness import ideal_paddle_sim as sim
from juggler_control.apex_trim import ApexTrim, observed_apex
from juggler_control.impact_model import GRAVITY, predict_ball
from juggler_control.mirror_law import MirrorLaw

SET_POINT = np.array([0.0, 0.45, 0.6])
#: the rig's impact departs from eq. (14)'s ideal one: a lower restitution (the law assumes 0.8)
#: and a constant horizontal kick of the post-impact velocity (a tilted normal at contact)
TRUE_ALPHA = 0.795
KICK = np.array([0.0, 0.0, 0.0, 0.001, -0.004, 0.0])


def _apexes(trim: ApexTrim | None, flights: int) -> np.ndarray:
    """Apexes (flights, 3) of the biased closed loop; the law aims where ``trim`` says."""
    w = sim.apex_to_state(np.array([*SET_POINT, 0.0, 0.0]))
    out = []
    for _ in range(flights):
        aim = SET_POINT if trim is None else trim.aim(SET_POINT)
        law = MirrorLaw(apex_height=aim[2], apex_position=(aim[0], aim[1]))
        imp = sim.next_impact(law, w, TRUE_ALPHA)
        after = imp.w_after + KICK
        t_apex = after[5] / GRAVITY
        before, past = predict_ball(after, t_apex - 1e-3), predict_ball(after, t_apex + 1e-3)
        if trim is not None:
            trim.update(SET_POINT, before, past)
        out.append(observed_apex(past))
        w = predict_ball(after, t_apex)
    return np.array(out)


def test_observed_apex_is_the_flight_apex() -> None:
    w = np.array([0.1, 0.4, 0.5, 0.2, -0.1, 1.5])
    t = w[5] / GRAVITY
    apex = predict_ball(w, t)
    np.testing.assert_allclose(observed_apex(predict_ball(w, t + 0.0013)), apex[:3], atol=1e-12)
    np.testing.assert_allclose(observed_apex(w), apex[:3], atol=1e-12)


def test_bias_without_trim_then_removed_by_it() -> None:
    untrimmed = _apexes(None, 30)[10:]
    bias = untrimmed.mean(axis=0) - SET_POINT
    # the constant departure gives a constant apex error, far larger than its spread
    assert abs(bias[2]) > 0.003 and np.hypot(bias[0], bias[1]) > 0.003
    assert untrimmed.std(axis=0).max() < 0.2 * np.abs(bias).max()
    trim = ApexTrim()
    trimmed = _apexes(trim, 40)[20:]
    err = trimmed - SET_POINT
    assert np.sqrt(np.mean(err[:, 2] ** 2)) < 2e-4
    assert np.sqrt(np.mean(err[:, 0] ** 2 + err[:, 1] ** 2)) < 3e-4
    assert trim.flights == 40 and trim.gated == 0
    # the trim converged on minus the bias of the aim point, not on a number given to it
    np.testing.assert_allclose(trim.offset, -bias, atol=1.5e-3)


def test_gate_leaves_transients_out_and_clamp_holds() -> None:
    trim = ApexTrim(gate=0.03, max_trim=0.01)
    rising = np.array([0.0, 0.5, 0.6, 0.0, 0.0, 0.01])
    falling = np.array([0.0, 0.5, 0.6, 0.0, 0.0, -0.01])
    assert trim.update(SET_POINT, rising, falling) is None           # 5 cm off: a transient
    assert trim.gated == 1 and not trim.offset.any()
    beta = np.array([0.0, 0.005, -0.002])        # a plant whose apex is its aim point + beta
    for _ in range(40):
        apex = trim.aim(SET_POINT) + beta
        trim.update(SET_POINT, rising, np.array([*apex, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(trim.offset, -beta, atol=1e-6)
    assert trim.update(SET_POINT, falling, falling) is None           # no apex between them
    far = ApexTrim(gain=1.0, max_trim=0.002)
    far.update(SET_POINT, rising, np.array([*(SET_POINT + beta), 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(far.offset, [0.0, -0.002, 0.002])
    with pytest.raises(ValueError, match='gain'):
        ApexTrim(gain=2.5)
