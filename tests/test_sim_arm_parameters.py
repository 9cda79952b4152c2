"""The simulator's arm can differ from the nominal files: a perturbed datasheet applied to the
MuJoCo model gives MuJoCo the perturbed mass matrix, bias forces and friction (identification
against it:
juggler_bringup/test/test_calibrate.py)."""

import mujoco
import numpy as np
import pytest

from juggler_control.arm_parameter_file import load_arm_model, write_parameter_file
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_sim.scene import SceneOptions
from juggler_sim.world import SimWorld


@pytest.fixture(scope='module')
def perturbed_file(tmp_path_factory):
    files = {}
    for robot in ('buehgler', 'wall_arm'):
        truth = perturbed_arm(load_arm_model(robot))
        files[robot] = (
            truth,
            write_parameter_file(truth, tmp_path_factory.mktemp(robot) / "rig.yaml"),
        )
    return files


@pytest.mark.parametrize('robot', ['buehgler', 'wall_arm'])
def test_mujoco_has_the_perturbed_dynamics(robot, perturbed_file):
    truth, path = perturbed_file[robot]
    world = SimWorld(SceneOptions(robot=robot, n_balls=1, cameras=False), arm_parameters=str(path))
    nominal = SimWorld(SceneOptions(robot=robot, n_balls=1, cameras=False))
    dyn = SerialChainDynamics(truth.dynamics_chain())
    m, d = world.model, world.data
    idx = world._arm_dof
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = 0.5 * (truth.position_min + truth.position_max) + rng.uniform(-0.3, 0.3, truth.dof)
        qd = rng.normal(0.0, 1.0, truth.dof)
        world.set_arm_state(q, qd)
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        assert full[np.ix_(idx, idx)] == pytest.approx(dyn.mass_matrix(q), abs=1e-9)
        assert d.qfrc_bias[idx] == pytest.approx(dyn.bias(q, qd), abs=1e-9)
    assert m.dof_damping[idx] == pytest.approx(truth.damping)
    assert m.dof_frictionloss[idx] == pytest.approx(truth.coulomb)
    assert not np.allclose(nominal.model.body_mass, m.body_mass)
