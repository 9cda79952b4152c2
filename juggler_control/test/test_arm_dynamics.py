"""Arm dynamics: M(q) SPD, energy balance along an integrated motion, g(q) = dV/dq."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_control.arm_dynamics import ArmDynamics
from juggler_description import buehgler_kinematics as bk

ARM = ArmDynamics()
LIM = bk.default_datasheet().joints


def random_q(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(LIM.position_min, LIM.position_max)


def test_mass_matrix_symmetric_positive_definite_and_kinetic_energy() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        q, qd = random_q(rng), rng.normal(size=3)
        m = ARM.mass_matrix(q)
        np.testing.assert_allclose(m, m.T, atol=1e-12)
        # the serial chain's M (com Jacobians) against the float RNEA's columns M e_j
        columns = [ARM.rnea(q, np.zeros(3), e, gravity=False) for e in np.eye(3)]
        np.testing.assert_allclose(m, np.column_stack(columns), atol=1e-12)
        assert np.min(np.linalg.eigvalsh(m)) > 0
        # 1/2 qd^T M qd equals the kinetic energy summed over the links.
        assert 0.5 * qd @ m @ qd == pytest.approx(ARM.kinetic_energy(q, qd), rel=1e-12)


def test_gravity_is_gradient_of_potential() -> None:
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(20):
        q = random_q(rng)
        fd = np.array(
            [
                (ARM.potential_energy(q + h * e) - ARM.potential_energy(q - h * e)) / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(ARM.gravity_torque(q), fd, atol=1e-7)


def test_coriolis_from_christoffel_symbols() -> None:
    """C qd from the Lagrangian: (dM/dt) qd - 1/2 d/dq (qd^T M qd), by finite differences of M."""
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(10):
        q, qd = random_q(rng), rng.normal(size=3)
        dm = [
            (ARM.mass_matrix(q + h * e) - ARM.mass_matrix(q - h * e)) / (2 * h) for e in np.eye(3)
        ]
        mdot = sum(dm[k] * qd[k] for k in range(3))
        expected = mdot @ qd - 0.5 * np.array([qd @ dm[k] @ qd for k in range(3)])
        np.testing.assert_allclose(ARM.coriolis(q, qd), expected, atol=1e-7)


def test_energy_consistency_along_integrated_motion() -> None:
    """d/dt KE = qd^T (tau - g - D qd) and E(T) - E(0) = integral of qd^T (tau - D qd)."""
    q, qd = np.array([0.2, -1.3, 0.3]), np.array([1.0, -2.0, 3.0])
    tau = np.array([5.0, -3.0, 1.0])
    dt = 1e-3
    energy0 = ARM.kinetic_energy(q, qd) + ARM.potential_energy(q)
    work = 0.0
    for _ in range(200):
        power = qd @ (tau - ARM.damping * qd)
        ke0, qd_before = ARM.kinetic_energy(q, qd), qd
        q_new, qd_new = ARM.step_rk4(q, qd, tau, dt)
        # Instantaneous balance at the midpoint (central difference of KE).
        qd_mid = 0.5 * (qd_before + qd_new)
        q_mid = ARM.step_rk4(q, qd, tau, 0.5 * dt)[0]
        dke = (ARM.kinetic_energy(q_new, qd_new) - ke0) / dt
        expected = qd_mid @ (tau - ARM.gravity_torque(q_mid) - ARM.damping * qd_mid)
        assert dke == pytest.approx(expected, rel=1e-3, abs=1e-3)
        work += 0.5 * dt * (power + qd_new @ (tau - ARM.damping * qd_new))
        q, qd = q_new, qd_new
    energy1 = ARM.kinetic_energy(q, qd) + ARM.potential_energy(q)
    assert energy1 - energy0 == pytest.approx(work, rel=1e-5, abs=1e-6)


def test_inverse_forward_dynamics_roundtrip() -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        q, qd, qdd = random_q(rng), rng.normal(size=3), rng.normal(size=3)
        tau = ARM.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(tau, ARM.mass_matrix(q) @ qdd + ARM.bias(q, qd), atol=1e-12)
        np.testing.assert_allclose(ARM.forward_dynamics(q, qd, tau), qdd, atol=1e-10)
