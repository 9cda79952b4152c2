"""Eq. (8): both forms agree, the closed loop is xdd_R = u_R (eqs. 9-10), and a racket reference is
tracked on the full nonlinear arm dynamics; torques clip at the datasheet limits."""

import math

import numpy as np
import pytest

from juggler_control.task_space_control import TaskSpaceController
from juggler_description.wall_arm_kinematics import (
    NOMINAL_SEED,
    inverse_kinematics,
    pose_error,
    racket_jacobian,
    racket_jacobian_dot_qd,
    racket_pose,
)

NOMINAL = np.array([0.65, -0.25, 0.35, 0.0, math.radians(-15.0)])


def test_both_forms_of_eq8_agree_and_linearise():
    ctl = TaskSpaceController()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd, u = (
            NOMINAL_SEED + rng.normal(scale=0.2, size=5),
            rng.normal(size=5),
            rng.normal(size=5),
        )
        m_r, c_r_xd, n_r = ctl.task_space_model(q, qd)
        j = racket_jacobian(q)
        tau_paper = j.T @ (m_r @ u + c_r_xd + n_r) + ctl.arm.damping * qd
        tau = ctl.compensator(q, qd, u)
        assert tau == pytest.approx(tau_paper, rel=1e-9, abs=1e-9)
        qdd = ctl.dynamics.forward_dynamics(q, qd, tau)
        assert j @ qdd + racket_jacobian_dot_qd(q, qd) == pytest.approx(u, abs=1e-7)


def test_tracks_a_racket_reference_on_the_arm_dynamics():
    """Swing the racket +-5 cm in z and +-5 deg in theta_Ry at 1.5 Hz; 1 kHz semi-implicit Euler."""
    ctl = TaskSpaceController()
    w = 2 * math.pi * 1.5
    amp = np.array([0.0, 0.0, 0.05, 0.0, math.radians(5.0)])

    def ref(t: float):
        return (
            NOMINAL + amp * math.sin(w * t),
            amp * w * math.cos(w * t),
            -amp * w * w * math.sin(w * t),
        )

    q = inverse_kinematics(
        NOMINAL + np.array([0.01, -0.01, 0.0, 0.02, 0.0])
    )  # start off the reference
    qd = np.zeros(5)
    dt, worst = 1e-3, np.zeros(5)
    for k in range(2000):
        t = k * dt
        tau = ctl.torque(q, qd, *ref(t))
        qd = qd + dt * ctl.dynamics.forward_dynamics(q, qd, tau)
        q = q + dt * qd
        if t > 0.5:
            worst = np.maximum(worst, np.abs(pose_error(ref(t + dt)[0], racket_pose(q))))
    assert np.all(worst[:3] < 1e-3) and np.all(worst[3:] < math.radians(0.1))


def test_torque_clips_at_the_limits():
    ctl = TaskSpaceController()
    q = inverse_kinematics(NOMINAL)
    tau = ctl.torque(
        q, np.zeros(5), NOMINAL + np.array([0.5, 0.5, 0.5, 1.0, 1.0]), np.zeros(5), np.zeros(5)
    )
    assert np.all(np.abs(tau) <= ctl.arm.torque_max)
    assert np.any(np.abs(tau) == ctl.arm.torque_max)
