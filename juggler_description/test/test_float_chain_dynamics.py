"""The float forward dynamics (``FloatChain.mass_matrix`` by composite rigid bodies, the RNEA bias,
a Cholesky solve) against the numpy model ``ChainDynamics`` (Jacobian-form M, numpy RNEA,
``np.linalg.solve``): random states of both arms and of a random chain with a locked joint and
full (non-principal) inertias. MuJoCo's view of the same is in
``juggler_control/test/test_arm_dynamics_vs_mujoco.py``."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_description.buehgler_kinematics import buehgler_chain, load_arm_datasheet
from juggler_description.chain_dynamics import ChainDynamics
from juggler_description.float_chain import float_chain, solve_spd
from juggler_description.serial_chain import Joint, RigidBody, SerialChain
from juggler_description.wall_arm_kinematics import load_wall_arm

GRAVITY = 9.81


def _random_chain(rng: np.random.Generator) -> tuple[SerialChain, np.ndarray]:
    """Five joints, the third locked, random axes, offsets, coms and full inertias."""
    joints = []
    for i in range(5):
        axis = rng.normal(size=3)
        a = rng.normal(size=(3, 3))
        inertia = a @ a.T * 0.01 + 0.001 * np.eye(3)
        link = RigidBody(float(rng.uniform(0.2, 3.0)), rng.normal(scale=0.2, size=3), inertia)
        joints.append(Joint(f'j{i}', rng.normal(scale=0.3, size=3), axis / np.linalg.norm(axis),
                            link, 0.4 if i == 2 else None))
    return (SerialChain(tuple(joints), rng.normal(scale=0.1, size=3)),
            rng.uniform(0.0, 0.5, size=4))


def _arms() -> list[tuple[str, SerialChain, np.ndarray]]:
    ds, wall = load_arm_datasheet(), load_wall_arm()
    chain, damping = _random_chain(np.random.default_rng(7))
    return [('buehgler', buehgler_chain(ds), np.array(ds.joints.damping)),
            ('wall_arm', wall.chain, wall.damping), ('random', chain, damping)]


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize('name,chain,damping', _arms(), ids=lambda v: v if isinstance(v, str)
                         else '')
def test_float_forward_dynamics_matches_the_numpy_model(name, chain, damping):
    ref, fast = ChainDynamics(chain, damping, GRAVITY), float_chain(chain)
    rng = np.random.default_rng(11)
    for _ in range(100):
        q = rng.uniform(-np.pi, np.pi, chain.dof)
        qd, tau = rng.normal(scale=3.0, size=chain.dof), rng.normal(scale=20.0, size=chain.dof)
        m = ref.mass_matrix(q)
        assert _rel(fast.mass_matrix(q), m) < 1e-12
        qdd = ref.forward_dynamics(q, qd, tau)
        # M's condition number (up to ~1e3 here) scales the rounding of both solves
        assert _rel(fast.forward_dynamics(q, qd, tau, GRAVITY, damping), qdd) < 1e-12
        # and it is the solution: M qdd + bias = tau
        back = m @ np.array(fast.forward_dynamics(q, qd, tau, GRAVITY, damping)) + ref.bias(q, qd)
        assert _rel(back, tau) < 1e-12


def test_the_kept_frames_are_not_another_configurations():
    """M at q after an RNEA at another q (the frames kept for the last q only)."""
    _, chain, damping = _arms()[0]
    ref, fast = ChainDynamics(chain, damping, GRAVITY), float_chain(chain)
    q, other = np.array([0.3, -1.2, 0.5]), np.array([-2.0, -0.4, 1.0])
    fast.rnea(other, np.zeros(3), np.zeros(3), GRAVITY)
    assert _rel(fast.mass_matrix(q), ref.mass_matrix(q)) < 1e-12


def test_cholesky_solves_and_refuses_what_is_not_positive_definite():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 5))
    m, b = a @ a.T + 0.1 * np.eye(5), rng.normal(size=5)
    assert _rel(solve_spd(m.tolist(), b.tolist()), np.linalg.solve(m, b)) < 1e-12
    with pytest.raises(ValueError, match='not positive definite'):
        solve_spd([[1.0, 2.0], [2.0, 1.0]], [1.0, 1.0])
