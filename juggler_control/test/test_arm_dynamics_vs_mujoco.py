"""The controller's Lagrangian model against MuJoCo on the simulator's MJCF (juggler_sim/models)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from juggler_control.arm_dynamics import ArmDynamics

mujoco = pytest.importorskip('mujoco')

MJCF = Path(__file__).resolve().parents[2] / 'juggler_sim' / 'juggler_sim' / 'models' / 'buehgler.xml'
pytestmark = pytest.mark.skipif(not MJCF.is_file(), reason=f'{MJCF} not present')


def arm_dofs(model: 'mujoco.MjModel') -> np.ndarray:
    return np.array([model.jnt_dofadr[model.joint(f'joint{i}').id] for i in (1, 2, 3)])


def test_mass_matrix_bias_and_damping_match_mujoco() -> None:
    model = mujoco.MjModel.from_xml_path(str(MJCF))
    data = mujoco.MjData(model)
    dofs = arm_dofs(model)
    qpos_adr = np.array([model.jnt_qposadr[model.joint(f'joint{i}').id] for i in (1, 2, 3)])
    arm = ArmDynamics()
    np.testing.assert_allclose(model.dof_damping[dofs], arm.damping, atol=1e-12)
    np.testing.assert_allclose(model.dof_armature[dofs], 0.0, atol=1e-12)  # our model has no rotor inertia
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform([-3.0, -2.7, -1.1], [3.0, -0.4, 1.1])
        qd = rng.normal(size=3) * 3.0
        data.qpos[qpos_adr] = q
        data.qvel[dofs] = qd
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)  # MuJoCo 4 signature (m, d, dst)
        np.testing.assert_allclose(arm.mass_matrix(q), full[np.ix_(dofs, dofs)], atol=1e-10)
        # qfrc_bias = C qd + g (MuJoCo keeps passive damping in qfrc_passive).
        np.testing.assert_allclose(arm.rnea(q, qd, np.zeros(3)), data.qfrc_bias[dofs], atol=1e-9)
        np.testing.assert_allclose(-arm.damping * qd, data.qfrc_passive[dofs], atol=1e-12)
