"""The simulator's arm can differ from the nominal files: a perturbed datasheet applied to the MuJoCo
model gives MuJoCo the perturbed mass matrix, bias forces and friction, and identification against
that simulator (computed torque on the *nominal* model tracking an excitation, 500 Hz) recovers it."""

import numpy as np
import pytest

from juggler_control.arm_identification import MotionData, identify, torque_rms
from juggler_control.arm_parameter_file import load_arm_model, write_parameter_file
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.excitation_trajectory import design_excitation
from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_sim.scene import SceneOptions
from juggler_sim.world import SimWorld

import mujoco


@pytest.fixture(scope='module')
def perturbed_file(tmp_path_factory):
    files = {}
    for robot in ('buehgler', 'wall_arm'):
        truth = perturbed_arm(load_arm_model(robot))
        files[robot] = (truth, write_parameter_file(truth, tmp_path_factory.mktemp(robot) / 'rig.yaml'))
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


def run_excitation(world: SimWorld, nominal, excitation, rate: float = 500.0):
    """Computed torque on the nominal model, tracking the excitation, torque held per period."""
    dyn = SerialChainDynamics(nominal.dynamics_chain(), nominal.damping)
    steps = int(round(1.0 / rate / world.timestep))
    t = np.arange(0.0, excitation.duration, 1.0 / rate)
    q_ref, qd_ref, qdd_ref = excitation.sample(t)
    world.set_arm_state(q_ref[0], np.zeros(nominal.dof))
    qs, qds, taus = [], [], []
    for k in range(len(t)):
        state = world.joint_state()
        e, ed = q_ref[k] - state.q, qd_ref[k] - state.qd
        tau = np.clip(dyn.inverse_dynamics(state.q, state.qd, qdd_ref[k] + 1600.0 * e + 80.0 * ed),
                      -nominal.torque_max, nominal.torque_max)
        qs.append(state.q.copy())
        qds.append(state.qd.copy())
        taus.append(tau)
        world.step(tau, steps)
    return MotionData.from_states(t, np.array(qs), np.array(qds), np.array(taus))


def test_identification_against_the_perturbed_simulator(perturbed_file):
    truth, path = perturbed_file['buehgler']
    nominal = load_arm_model('buehgler')
    world = SimWorld(SceneOptions(robot='buehgler', n_balls=1, cameras=False), arm_parameters=str(path))
    exc, _ = design_excitation(nominal, duration=12.0, period=6.0, candidates=3, seed=1)
    data = run_excitation(world, nominal, exc)
    base, fit, phys = identify(nominal, data)
    held_exc, _ = design_excitation(nominal, duration=8.0, period=4.0, candidates=1, seed=9)
    held = run_excitation(world, nominal, held_exc)
    rms_nominal, rms_calibrated = torque_rms(base, nominal, held), torque_rms(base, phys.model, held)
    print('held-out torque RMS nominal', rms_nominal, 'calibrated', rms_calibrated)
    assert np.all(rms_calibrated < 0.2 * rms_nominal)
    assert phys.model.damping == pytest.approx(truth.damping, rel=0.25, abs=0.02)
    assert phys.model.coulomb == pytest.approx(truth.coulomb, rel=0.1, abs=0.02)
    true_beta, nominal_beta = base.of(truth.theta()), base.of(nominal.theta())
    assert np.linalg.norm(phys.beta - true_beta) < 0.2 * np.linalg.norm(nominal_beta - true_beta)
