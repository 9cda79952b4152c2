"""Computed-torque controller: exact feed-forward, error dynamics, limits, and tracking the mirror
law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from juggler_bringup.harness import ideal_paddle_sim as sim
from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.computed_torque import ComputedTorqueController, TrackingGains
from juggler_control.impact_model import predict_ball
from juggler_control.mirror_law import MirrorLaw

ARM = ArmDynamics()
CTRL = ComputedTorqueController()
LEVEL = np.array([-1.3, -0.5 * math.pi, 0.0])


def test_default_gains_critically_damped() -> None:
    g = TrackingGains()
    np.testing.assert_allclose(np.square(g.kd), 4 * np.asarray(g.kp))
    assert 30 <= min(g.natural_frequency) and max(g.natural_frequency) <= 50
    np.testing.assert_allclose(g.damping_ratio, 1.0)
    assert TrackingGains.from_frequency(40.0) == g


def test_zero_error_gives_inverse_dynamics() -> None:
    q, qd, qdd = np.array([0.3, -1.2, 0.2]), np.array([0.5, -1.0, 0.3]), np.array([2.0, 1.0, -3.0])
    cmd = CTRL.command(q, qd, q, qd, qdd)
    np.testing.assert_allclose(cmd.tau, ARM.inverse_dynamics(q, qd, qdd), atol=1e-12)
    np.testing.assert_allclose(CTRL.torque(q, qd, q, qd, qdd), cmd.tau)
    # pd_only with zero error is gravity compensation alone.
    np.testing.assert_allclose(
        CTRL.torque(q, qd, q, qd, qdd, pd_only=True), ARM.gravity_torque(q), atol=1e-12
    )
    assert not cmd.saturated.any() and not cmd.reference_clamped.any()


def run(
    ctrl: ComputedTorqueController,
    q0: np.ndarray,
    reference,
    duration: float,
    dt: float = 1e-3,
    control_period: float = 2e-3,
) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Arm (RK4 at dt) under torques computed every control_period and held (as in lockstep)."""
    q, qd = q0.copy(), np.zeros(3)
    log = []
    steps_per_tick = round(control_period / dt)
    for k in range(round(duration / dt)):
        t = k * dt
        if k % steps_per_tick == 0:
            q_ref, qd_ref, qdd_ref = reference(t)
            tau = ctrl.command(q, qd, q_ref, qd_ref, qdd_ref).tau
            log.append((t, q - q_ref, tau))
        q, qd = ARM.step_rk4(q, qd, tau, dt)
    return log


def test_error_decays_critically_damped() -> None:
    """Exact model: e'' + Kd e' + Kp e = 0, so a 0.05 rad error is gone (< 1e-3) after 0.25 s."""
    target = LEVEL

    def hold(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return target, np.zeros(3), np.zeros(3)

    log = run(CTRL, target + 0.05, hold, 0.3)
    errors = np.array([np.max(np.abs(e)) for _, e, _ in log])
    assert errors[-1] < 1e-3
    assert np.all(np.diff(errors) <= 1e-9)  # critically damped: no overshoot
    # Gravity holds with zero steady-state error in pd_only mode too.
    pd = ComputedTorqueController(pd_only=True)
    log_pd = run(pd, target + 0.02, hold, 0.5)
    assert np.max(np.abs(log_pd[-1][1])) < 1e-3


def test_torque_clipping_and_reference_clamping() -> None:
    q = LEVEL
    cmd = CTRL.command(q, np.zeros(3), q + np.array([0.0, 0.5, 0.0]), np.zeros(3), np.zeros(3))
    assert cmd.saturated.tolist() == [False, True, False] and abs(cmd.tau[1]) == pytest.approx(60.0)
    assert abs(cmd.tau_unclipped[1]) > 60.0
    cmd = CTRL.command(
        q, np.zeros(3), np.array([-1.3, -0.1, 0.0]), np.array([0.0, 3.0, 0.0]), np.ones(3)
    )
    assert cmd.reference_clamped.tolist() == [False, True, False]
    q_c, qd_c, qdd_c, _ = CTRL.clamp_reference(
        np.array([-1.3, -0.1, 0.0]), np.array([0.0, 3.0, 0.0]), np.ones(3)
    )
    assert q_c[1] == pytest.approx(-0.35) and qd_c[1] == 0.0 and qdd_c[1] == 0.0 and qdd_c[0] == 1.0


def test_tracks_the_mirror_law_reference_through_an_impact() -> None:
    """Arm + computed torque following m(w(t)) over one bounce: small error at impact, torques in
    range."""
    law = MirrorLaw()
    w0 = sim.apex_to_state(sim.fixed_point(law) + np.array([0.03, -0.02, 0.05, 0.05, 0.0]))
    imp = sim.next_impact(law, w0)

    def ball(t: float) -> np.ndarray:
        return predict_ball(w0, t) if t < imp.t else predict_ball(imp.w_after, t - imp.t)

    def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return law.reference(ball(t))

    q0 = law.position(w0)
    log = run(CTRL, q0, reference, imp.t + 0.1)
    # The last tick before the impact: the reference itself jumps at the impact (the rate terms
    # kappa01 rhodot_b, kappa11 phidot_b of eq. 14 jump with the ball's velocity).
    before = [row for row in log if row[0] < imp.t][-1]
    assert np.max(np.abs(before[1])) < 1e-4        # rad
    after = [row for row in log if row[0] > imp.t + 0.09][0]
    assert np.max(np.abs(after[1])) < 5e-3  # the ~0.015 rad post-impact step is tracked out
    assert np.max([np.max(np.abs(tau) / CTRL.tau_max) for _, _, tau in log]) < 1.0
