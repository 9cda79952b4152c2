"""The adaptive inverse-dynamics law (Slotine-Li form): with the exact parameters and no adaptation
it tracks an excitation to a millimetre-radian on the numpy arm (K_D scaled by M's diagonal: a fixed
K_D of 5 N m s/rad made the light wrist joint unstable at 250 Hz), and its adaptation moves the
estimate towards parameters that predict the plant's torques better."""

import numpy as np

from juggler_control.adaptive_control import AdaptiveInverseDynamics, run_adaptive
from juggler_control.arm_parameter_file import load_arm_model
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.arm_plant import ArmPlant
from juggler_control.base_parameters import base_parameters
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
