"""The adaptive inverse-dynamics law (Slotine-Li form): with the exact parameters and no adaptation
it tracks an excitation to a millimetre-radian on the numpy arm (K_D scaled by M's diagonal: a fixed
K_D of 5 N m s/rad made the light wrist joint unstable at 250 Hz), and its adaptation moves the
estimate towards parameters that predict the plant's torques better."""

import numpy as np

from juggler_control import adaptive_control as gain
from juggler_control.adaptive_control import AdaptiveInverseDynamics, run_adaptive
from juggler_control.arm_parameter_file import load_arm_model
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.arm_plant import ArmPlant
from juggler_control.base_parameters import base_parameters
from juggler_control.dynamic_regressor import regressor
from juggler_control.excitation_trajectory import design_excitation
from juggler_control.serial_chain_dynamics import SerialChainDynamics


def controller(model, base, exc, gamma):
    kd = 20.0 * np.diag(SerialChainDynamics(model.dynamics_chain()).mass_matrix(exc.centre))
    return AdaptiveInverseDynamics(model.chain, base, base.of(model.theta()), gamma, kd,
                                   np.full(model.dof, 20.0), model.torque_max)


def test_exact_model_tracks():
    model = load_arm_model('buehgler')
    base = base_parameters(model.chain)
    exc, _ = design_excitation(model, duration=1.0, period=3.0, candidates=1, seed=1)
    run = run_adaptive(
        controller(model, base, exc, np.zeros(base.count)),
        ArmPlant(model, exc.centre).step,
        exc.centre,
        np.zeros(3),
        exc,
        rate=250.0,
    )
    assert np.abs(np.array(run.error)).max() < 2e-3


def test_adaptation_reduces_the_torque_error():
    nominal = load_arm_model('buehgler')
    truth = perturbed_arm(nominal)
    base = base_parameters(nominal.chain)
    exc, _ = design_excitation(nominal, duration=1.0, period=3.0, candidates=1, seed=1)
    plant = ArmPlant(truth, exc.centre)
    ctl = controller(nominal, base, exc, np.full(base.count, 0.5))
    run = run_adaptive(ctl, plant.step, exc.centre, np.zeros(3), exc, rate=250.0)
    true_beta = base.of(truth.theta())
    # The Lyapunov argument: beta_tilde^T Gamma^-1 beta_tilde does not grow (up to discretisation).
    start, end = run.beta[0] - true_beta, run.beta[-1] - true_beta
    assert end @ (end / ctl.gamma) <= 1.05 * (start @ (start / ctl.gamma))
    assert np.sqrt(np.mean(np.array(run.error) ** 2)) < 0.02


def test_adaptation_gains_bound_each_joints_spring():
    """mean_n (Y Gamma Y^T)_jj / M_jj <= bandwidth^2 on every joint, whatever the columns' scales
    and the joints' inertias (here 4 decades apart, as the wall arm's shoulder and racket roll)."""
    rng = np.random.default_rng(3)
    m = np.array([2.0, 0.5, 0.01, 2e-4])
    y = rng.normal(size=(400, 4, 12)) * rng.uniform(0.01, 100.0, size=12)
    y[:, 3, :6] = 0.0                      # columns that do not reach the wrist
    gamma = gain.adaptation_gains(y, m, bandwidth=5.0)
    spring = np.mean(np.einsum('njk,k,njk->nj', y, gamma, y), axis=0) / m
    assert np.all(spring <= 25.0 * (1 + 1e-9))
    assert spring.max() > 0.1 * 25.0       # and not vanishingly small


def test_no_adaptation_while_the_torque_is_clipped():
    model = load_arm_model('buehgler')
    base = base_parameters(model.chain)
    exc, _ = design_excitation(model, duration=1.0, period=3.0, candidates=1, seed=1)
    ctl = controller(model, base, exc, np.full(base.count, 0.5))
    ctl.torque_max = np.full(model.dof, 1e-3)           # every torque clipped
    beta0 = ctl.beta.copy()
    q_d, qd_d, qdd_d = (x[0] for x in exc.sample(np.array([0.5])))
    tau = ctl.torque(exc.centre, np.zeros(3), q_d, qd_d, qdd_d, 0.004)
    assert np.all(np.abs(tau) <= 1e-3)
    assert np.array_equal(ctl.beta, beta0) and ctl.saturated == 1


def test_wall_arm_adapts_without_diverging():
    """The wall arm (5 joints, 39 base parameters) from its nominal file on the perturbed plant:
    with Gamma normalised by mean(Y^2) alone its estimate was 55x off 0.4 s in and every joint
    at its torque limit; with adaptation_gains it tracks and the estimate does not grow."""
    nominal = load_arm_model('wall_arm')
    truth = perturbed_arm(nominal)
    base = base_parameters(nominal.chain)
    exc, _ = design_excitation(nominal, duration=1.0, period=3.0, candidates=1, seed=1)
    m = np.diag(SerialChainDynamics(nominal.dynamics_chain()).mass_matrix(exc.centre))
    y = base.reduce(regressor(nominal.chain, *exc.sample(np.arange(0.0, 1.0, 0.02))))
    ctl = AdaptiveInverseDynamics(nominal.chain, base, base.of(nominal.theta()),
                                  gain.adaptation_gains(y, m, 5.0), 20.0 * m,
                                  np.full(nominal.dof, 20.0), nominal.torque_max)
    run = run_adaptive(ctl, ArmPlant(truth, exc.centre).step, exc.centre,
                       np.zeros(nominal.dof), exc, rate=250.0)
    true_beta = base.of(truth.theta())
    err = [np.linalg.norm(b - true_beta) for b in run.beta]
    assert np.abs(np.array(run.error)).max() < 0.3
    assert err[-1] <= err[0]
    assert ctl.saturated == 0
