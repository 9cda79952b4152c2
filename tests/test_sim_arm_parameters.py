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


def _held_racket_error(path, error_rate: float) -> np.ndarray:
    """The racket turned 5 deg in both angles over 0.3 s (smoothstep), then held to 1 s, on the
    MuJoCo wall arm with the file's friction, the task-space controller told the same file; the
    angle error (deg) at the end."""
    from juggler_control.task_space_control import TaskSpaceController
    from juggler_description.wall_arm_kinematics import load_wall_arm, racket_pose

    arm = load_wall_arm(path)
    world = SimWorld(SceneOptions(robot='wall_arm', n_balls=1, cameras=False),
                     spawn_balls=False, arm_parameters=str(path))
    controller = TaskSpaceController(arm, coulomb_error_rate=error_rate)
    x0 = racket_pose(world.joint_state().q, arm)
    turn, move, h = np.radians([5.0, -5.0]), 0.3, 0.002
    for k in range(500):
        s = min(k * h / move, 1.0)
        x_d, xd_d = x0.copy(), np.zeros(5)
        x_d[3:] += turn * (3.0 * s**2 - 2.0 * s**3)
        xd_d[3:] = turn * (6.0 * s - 6.0 * s**2) / move
        js = world.joint_state()
        world.step(controller.torque(js.q, js.qd, x_d, xd_d, np.zeros(5)), 2)
    return np.degrees(racket_pose(world.joint_state().q, arm)[3:] - x_d[3:])


def test_a_racket_held_against_dry_friction_reaches_its_reference(perturbed_file):
    """MuJoCo's frictionloss sticks: with the Coulomb feedforward at the reference velocity alone
    (error rate 0) the light wrist stays where the PD cannot break the stiction (the wall rig's
    drops, docs/calibration.md); with the position error in it, it reaches the reference."""
    _, path = perturbed_file['wall_arm']
    stuck = _held_racket_error(path, 0.0)
    held = _held_racket_error(path, 10.0)
    assert np.max(np.abs(stuck)) > 0.5
    assert np.max(np.abs(held)) < 0.1
