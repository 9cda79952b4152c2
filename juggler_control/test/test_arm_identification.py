"""Arm identification on synthetic data with known answers: the regressor, the base parameters, the
least-squares and physically consistent fits, the excitation checks and the written file."""

import numpy as np
import pytest

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.arm_identification import (
    MotionData,
    PoorExcitationError,
    fit_base,
    identify,
    physically_consistent,
    torque_rms,
)
from juggler_control.arm_parameter_file import check_physical, load_arm_model, write_parameter_file
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.base_parameters import base_parameters
from juggler_control.dynamic_regressor import (
    ChainKinematics,
    regressor,
    rigid_body_regressor,
    rnea,
    slotine_li_regressor,
)
from juggler_control.excitation_trajectory import design_excitation
from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_control.task_space_control import wall_arm_dynamics
from juggler_description.buehgler_kinematics import load_arm_datasheet
from juggler_description.serial_chain import RigidBody
from juggler_description.wall_arm_kinematics import load_wall_arm

ROBOTS = ('buehgler', 'wall_arm')


def random_states(dof: int, n: int = 6, seed: int = 0):
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-2.0, 2.0, (n, dof)),
        rng.normal(0.0, 2.0, (n, dof)),
        rng.normal(0.0, 5.0, (n, dof)),
    )


def synthetic(model, truth, seed: int = 1, noise: float = 0.001, rate: float = 200.0):
    """The excitation of ``model`` (designed on it) with the torques of ``truth`` plus noise."""
    exc, _ = design_excitation(model, duration=12.0, period=6.0, candidates=4, seed=seed)
    q, qd, qdd = exc.sample(np.arange(0.0, exc.duration, 1.0 / rate))
    tau = regressor(truth.chain, q, qd, qdd) @ truth.theta()
    rng = np.random.default_rng(seed)
    return MotionData(q, qd, qdd, tau + rng.normal(0.0, noise * truth.torque_max, tau.shape)), exc


@pytest.mark.parametrize('robot', ROBOTS)
def test_regressor_times_parameters_is_the_inverse_dynamics(robot):
    model = load_arm_model(robot)
    ours = (
        ArmDynamics(load_arm_datasheet())
        if robot == "buehgler"
        else wall_arm_dynamics(load_wall_arm())
    )
    q, qd, qdd = random_states(model.dof)
    y = regressor(model.chain, q, qd, qdd)
    assert np.einsum('nip,p->ni', y, model.theta()) == pytest.approx(
        np.array([ours.inverse_dynamics(*s) for s in zip(q, qd, qdd)]), abs=1e-9)
    kin = ChainKinematics(model.chain, q)
    columns = np.stack(
        [rnea(kin, e, qd, qdd) for e in np.eye(y.shape[-1] - 2 * model.dof)], axis=-1
    )
    assert rigid_body_regressor(model.chain, q, qd, qdd) == pytest.approx(columns, abs=1e-12)


@pytest.mark.parametrize('robot', ROBOTS)
def test_slotine_li_regressor_is_christoffel(robot):
    """Y(q, qd, qd, qdd) is the plain regressor, and M_dot - 2C is skew (x^T (M_dot - 2C) x = 0)."""
    model = load_arm_model(robot)
    dyn = SerialChainDynamics(model.chain)
    theta = model.theta()
    q, qd, qdd = random_states(model.dof, seed=2)
    sl = slotine_li_regressor(model.chain, q, qd, qd, qdd)
    assert sl[..., : -2 * model.dof] == pytest.approx(
        rigid_body_regressor(model.chain, q, qd, qdd), abs=1e-12
    )
    rb = theta[:-2 * model.dof] - model.fixed_theta   # dyn is the chain without the racket
    zero = np.zeros_like(qd)
    h = 1e-6
    for k in range(len(q)):
        m_dot = (dyn.mass_matrix(q[k] + h * qd[k]) - dyn.mass_matrix(q[k] - h * qd[k])) / (2 * h)
        c = np.column_stack(
            [
                slotine_li_regressor(
                    model.chain, q[k : k + 1], qd[k : k + 1], e[None], zero[:1], 0.0
                )[0, :, : -2 * model.dof]
                @ rb
                for e in np.eye(model.dof)
            ]
        )
        skew = m_dot - 2.0 * c
        assert skew + skew.T == pytest.approx(np.zeros_like(skew), abs=1e-6)


@pytest.mark.parametrize('robot', ROBOTS)
def test_base_parameters_reproduce_every_torque(robot):
    model = load_arm_model(robot)
    base = base_parameters(model.chain)
    theta = perturbed_arm(model).theta()
    q, qd, qdd = random_states(model.dof, n=20, seed=3)
    y = regressor(model.chain, q, qd, qdd)
    assert base.reduce(y) @ base.of(theta) == pytest.approx(y @ theta, abs=1e-9)
    flat = y.reshape(-1, y.shape[-1])
    assert base.count == np.linalg.matrix_rank(flat) < flat.shape[1]
    assert base.describe(0)


@pytest.mark.parametrize('robot', ROBOTS)
def test_fit_recovers_the_perturbed_arm(robot, tmp_path):
    nominal = load_arm_model(robot)
    truth = perturbed_arm(nominal)
    data, _ = synthetic(nominal, truth)
    base, fit, phys = identify(nominal, data)
    true_beta = base.of(truth.theta())
    # Least squares: every base parameter within 4 standard errors (and the errors are small).
    assert np.all(np.abs(fit.beta - true_beta) < 4.0 * fit.std + 1e-9)
    held_out, _ = synthetic(nominal, truth, seed=5, noise=0.0)
    nominal_rms = torque_rms(base, nominal, held_out)
    calibrated_rms = torque_rms(base, phys.model, held_out)
    assert np.all(calibrated_rms < 0.05 * nominal_rms)
    assert np.all(calibrated_rms < 0.003 * nominal.torque_max)
    # Friction is identified itself, not only in combinations.
    assert phys.model.coulomb == pytest.approx(truth.coulomb, rel=0.05, abs=0.01)
    assert phys.model.damping == pytest.approx(truth.damping, rel=0.1, abs=0.01)
    # The written file is a datasheet the controller loads, and it reproduces the calibrated model.
    path = write_parameter_file(phys.model, tmp_path / 'arm.yaml', '# test')
    reloaded = load_arm_model(robot, path)
    assert reloaded.theta() == pytest.approx(phys.model.theta(), rel=1e-9, abs=1e-12)
    if robot == 'buehgler':
        controller_model = ArmDynamics(load_arm_datasheet(path))
    else:
        controller_model = wall_arm_dynamics(load_wall_arm(path))
    q, qd, qdd = random_states(nominal.dof, seed=4)
    rb = rigid_body_regressor(nominal.chain, q, qd, qdd) @ reloaded.theta()[:-2 * nominal.dof]
    assert np.array([controller_model.rnea(*s) for s in zip(q, qd, qdd)]) == pytest.approx(
        rb, abs=1e-9
    )


def test_a_joint_that_never_moved_is_named():
    nominal = load_arm_model('buehgler')
    data, _ = synthetic(nominal, nominal)
    still = data.q.copy()
    still[:, 2] = still[0, 2]
    qd = data.qd.copy()
    qd[:, 2] = 0.0
    with pytest.raises(PoorExcitationError, match='joint3'):
        fit_base(base_parameters(nominal.chain), nominal, MotionData(still, qd, data.qdd, data.tau))


def test_poor_excitation_gives_the_condition_number():
    """One slow sine on all joints together: every joint moves, but the data cannot separate the
    parameters."""
    nominal = load_arm_model('buehgler')
    t = np.arange(0.0, 10.0, 0.01)
    centre = np.array([0.0, -1.5, 0.0])
    q = centre + 0.5 * np.sin(t)[:, None]
    qd = 0.5 * np.cos(t)[:, None] * np.ones(3)
    qdd = -0.5 * np.sin(t)[:, None] * np.ones(3)
    tau = regressor(nominal.chain, q, qd, qdd) @ nominal.theta()
    with pytest.raises(
        PoorExcitationError, match=r"condition number [0-9.e+]+ .*richer excitation"
    ):
        fit_base(base_parameters(nominal.chain), nominal, MotionData(q, qd, qdd, tau))


def test_a_run_cut_short_is_refused():
    nominal = load_arm_model('buehgler')
    data, _ = synthetic(nominal, nominal)
    cut = data.select(slice(300, 310))
    with pytest.raises(PoorExcitationError):
        fit_base(base_parameters(nominal.chain), nominal, cut)


def test_impossible_parameters_are_never_written(tmp_path):
    nominal = load_arm_model('buehgler')
    bad = nominal.with_links(
        [RigidBody(-1.0, np.zeros(3), np.eye(3) * 0.01)]
        + [j.link for j in nominal.chain.joints[1:]],
        nominal.damping,
        nominal.coulomb,
    )
    with pytest.raises(ValueError, match='mass'):
        write_parameter_file(bad, tmp_path / 'bad.yaml')
    with pytest.raises(ValueError, match='triangle'):
        check_physical(
            [RigidBody(1.0, np.zeros(3), np.diag([0.01, 0.01, 0.05]))], np.zeros(1), np.zeros(1)
        )
    assert not (tmp_path / 'bad.yaml').exists()


def test_physical_fit_of_non_physical_least_squares_is_physical():
    """Noise so large that the LS base parameters are far off: the written model is still
    physical."""
    nominal = load_arm_model('buehgler')
    data, _ = synthetic(nominal, perturbed_arm(nominal), noise=0.3)
    base = base_parameters(nominal.chain)
    fit = fit_base(base, nominal, data)
    phys = physically_consistent(base, nominal, data, fit)
    check_physical(
        [j.link for j in phys.model.chain.joints], phys.model.damping, phys.model.coulomb
    )


@pytest.mark.parametrize('robot', ROBOTS)
def test_excitation_stays_within_limits(robot):
    model = load_arm_model(robot)
    exc, cond = design_excitation(model, duration=12.0, period=6.0, candidates=3, max_speed=2.0,
                                  max_acceleration=10.0)
    q, qd, qdd = exc.sample(np.arange(0.0, exc.duration, 0.005))
    assert np.all(q >= model.position_min) and np.all(q <= model.position_max)
    assert np.max(np.abs(qd)) <= 2.0 + 1e-9 and np.max(np.abs(qdd)) <= 10.0 + 1e-6
    assert np.abs(qd[0]).max() < 1e-9 and np.abs(qd[-1]).max() < 1e-3
    tau = regressor(model.chain, q, qd, qdd) @ model.theta()
    assert np.all(np.abs(tau) <= model.torque_max)
    assert cond < 100.0
