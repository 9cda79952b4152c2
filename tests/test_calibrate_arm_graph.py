"""Arm identification through the real processes: the simulator (with a perturbed arm the
controller is not told about) and the torque controller run as nodes in lockstep, the calibration
publishes an excitation reference and records; the fit recovers the simulator's arm."""

import numpy as np

from juggler_bringup.calibrate import live_excitation
from juggler_control.arm_identification import MotionData, identify, torque_rms
from juggler_control.arm_parameter_file import load_arm_model, write_parameter_file
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.excitation_trajectory import design_excitation


def test_calibrate_the_perturbed_simulator_through_the_graph(tmp_path):
    nominal = load_arm_model('buehgler')
    truth = perturbed_arm(nominal)
    rig = write_parameter_file(truth, tmp_path / 'arm_truth.yaml')
    exc, _ = design_excitation(nominal, duration=8.0, period=4.0, candidates=3, seed=1)
    t, q, qd, tau = live_excitation('buehgler', nominal, exc, {'arm_parameters': str(rig)},
                                    log_dir=tmp_path / 'logs')
    assert len(t) > 0.9 * 8.0 * 500.0
    split = int(0.75 * len(t))
    base, _, phys = identify(
        nominal, MotionData.from_states(t[:split], q[:split], qd[:split], tau[:split])
    )
    held = MotionData.from_states(t[split:], q[split:], qd[split:], tau[split:])
    assert np.all(torque_rms(base, phys.model, held) < 0.05 * torque_rms(base, nominal, held))
    true_beta = base.of(truth.theta())
    assert np.linalg.norm(phys.beta - true_beta) < 0.02 * np.linalg.norm(
        base.of(nominal.theta()) - true_beta
    )
