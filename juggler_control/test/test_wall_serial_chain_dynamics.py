"""General serial-chain RNEA: M(q) SPD and equal to RNEA columns, power balance, gravity = dV/dq,
and agreement with the Buehgler ArmDynamics (the same equations, so the Buehgler can use this
one)."""

import numpy as np
import pytest

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_description.buehgler_kinematics import buehgler_chain, default_datasheet
from juggler_description.serial_chain import Joint, SerialChain
from juggler_description.wall_arm_kinematics import NOMINAL_SEED, default_wall_arm


def wall_dynamics() -> SerialChainDynamics:
    arm = default_wall_arm()
    return SerialChainDynamics(arm.chain, arm.damping)


def states(n: int = 5, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield NOMINAL_SEED + rng.normal(scale=0.5, size=5), rng.normal(size=5), rng.normal(size=5)


def test_mass_matrix_is_spd_and_equals_rnea_columns():
    dyn = wall_dynamics()
    for q, _, _ in states():
        m = dyn.mass_matrix(q)
        cols = np.column_stack([dyn.rnea(q, np.zeros(5), e, gravity=False) for e in np.eye(5)])
        assert m == pytest.approx(cols, abs=1e-12)
        assert m == pytest.approx(m.T, abs=1e-14)
        assert np.all(np.linalg.eigvalsh(m) > 0.0)


def test_power_balance_and_gravity_gradient():
    dyn = wall_dynamics()
    for q, qd, qdd in states(seed=1):
        def energy(t: float) -> float:
            qt, qdt = q + t * qd + 0.5 * t * t * qdd, qd + t * qdd
            return dyn.kinetic_energy(qt, qdt) + dyn.potential_energy(qt)
        h = 1e-5
        power = (energy(h) - energy(-h)) / (2 * h)
        assert float(qd @ dyn.rnea(q, qd, qdd)) == pytest.approx(power, rel=1e-7, abs=1e-8)
        grad = [
            (dyn.potential_energy(q + h * e) - dyn.potential_energy(q - h * e)) / (2 * h)
            for e in np.eye(5)
        ]
        assert dyn.gravity_torque(q) == pytest.approx(grad, abs=1e-7)
        assert dyn.inverse_dynamics(q, qd, qdd) == pytest.approx(
            dyn.mass_matrix(q) @ qdd + dyn.bias(q, qd), abs=1e-10)


def test_same_as_the_buehgler_arm_dynamics():
    """ArmDynamics' float RNEA pass (its fast path) against the generic pass on the same chain."""
    ds = default_datasheet()
    chain = buehgler_chain(ds)
    ours, theirs = SerialChainDynamics(chain, np.array(ds.joints.damping)), ArmDynamics(ds)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, qd, qdd = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        assert ours.inverse_dynamics(q, qd, qdd) == pytest.approx(
            theirs.inverse_dynamics(q, qd, qdd), abs=1e-12
        )
        assert ours.rnea(q, qd, qdd, gravity=False) == pytest.approx(
            theirs.rnea(q, qd, qdd, gravity=False), abs=1e-12)


def test_locked_joint_is_rigid():
    """Locking J4 at 0 equals merging links 3 and 4 into one body."""
    arm = default_wall_arm()
    j = arm.chain.joints
    merged3 = j[2].link.combined(j[3].link.transformed(np.eye(3), j[3].offset))
    j5 = Joint(j[4].name, j[3].offset + j[4].offset, j[4].axis, j[4].link)
    chain = SerialChain((j[0], j[1], Joint(j[2].name, j[2].offset, j[2].axis, merged3), j5, j[5]),
                        arm.chain.tool_offset, arm.chain.tool_rotation)
    a, b = SerialChainDynamics(arm.chain), SerialChainDynamics(chain)
    for q, qd, qdd in states(3, seed=3):
        assert a.rnea(q, qd, qdd) == pytest.approx(b.rnea(q, qd, qdd), abs=1e-12)
