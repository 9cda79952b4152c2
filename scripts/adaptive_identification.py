"""The seed's identification beside least squares, on the perturbed arm (issue 13, item 2).

    .venv/bin/python scripts/adaptive_identification.py ROBOT [--duration 20] [--rate 250]

ROBOT's arm perturbed as ``juggler calibrate perturb`` does it (seed 13: masses and inertias
+-25 %, com <= 1 cm, viscous 3x + 0.05, Coulomb 2 % of the torque limits) is the plant (the
MuJoCo arm, ``--plant mujoco``, or ``arm_plant.ArmPlant``). The adaptive inverse-dynamics
controller (``adaptive_control``, from the nominal file's base parameters) tracks an excitation
(``design_excitation`` seed 1) and adapts; least squares (``arm_identification.identify``) fits
the same run's samples. Printed for each estimate (nominal, adaptive at the end, least squares,
the truth): the relative base-parameter error against the truth, the held-out torque RMS (a
second excitation, seed 101) and the tracking RMS when the same Slotine-Li controller,
adaptation off, tracks the held-out excitation with it; and the adaptive run's own tracking RMS
in its first and last quarter.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from juggler_control.adaptive_control import (
    AdaptiveInverseDynamics,
    adaptation_gains,
    run_adaptive,
)
from juggler_control.arm_identification import MotionData, identify, torque_rms
from juggler_control.arm_parameter_file import load_arm_model
from juggler_control.arm_perturbation import perturbed_arm
from juggler_control.arm_plant import ArmPlant
from juggler_control.base_parameters import base_parameters
from juggler_control.dynamic_regressor import regressor
from juggler_control.excitation_trajectory import design_excitation
from juggler_control.serial_chain_dynamics import SerialChainDynamics


def gains(nominal, base, exc, bandwidth: float, kd_scale: float, lam: float):
    """K_D = kd_scale diag M(q0) (the joints' own inertia, so the light wrist is as damped as the
    shoulder), Gamma by ``adaptation_gains`` along the excitation (the adaptation's spring at most
    ``bandwidth`` rad/s on every joint)."""
    m = np.diag(SerialChainDynamics(nominal.dynamics_chain()).mass_matrix(exc.centre))
    t = np.arange(0.0, exc.duration, 0.02)
    y = base.reduce(regressor(nominal.chain, *exc.sample(t)))
    return kd_scale * m, adaptation_gains(y, m, bandwidth), np.full(nominal.dof, lam)


def plant_maker(kind: str, robot: str, truth, workdir: Path):
    """plant(q0) -> step(tau, dt) -> (q, qd): the numpy arm, or the MuJoCo arm of juggler_sim with
    the truth's inertials and friction (what ``calibrate arm --simulate`` runs; ~100x cheaper
    per period than the numpy arm's 2.5e-4 s explicit substeps)."""
    if kind == 'numpy':
        return lambda q0: ArmPlant(truth, q0).step
    from juggler_control.arm_parameter_file import write_parameter_file
    from juggler_sim.scene import SceneOptions
    from juggler_sim.world import SimWorld

    path = write_parameter_file(truth, workdir / f'{robot}_truth.yaml', '# perturbed, seed 13')
    world = SimWorld(SceneOptions(robot=robot, n_balls=1, cameras=False),
                     arm_parameters=str(path))

    def make(q0):
        world.set_arm_state(q0, np.zeros(len(q0)))

        def step(tau, dt):
            world.step(tau, int(round(dt / world.timestep)))
            state = world.joint_state()
            return state.q.copy(), state.qd.copy()
        return step
    return make


def track(nominal, base, beta, exc, kd, lam, rate, plant):
    """The Slotine-Li controller with ``beta`` frozen on the truth's plant: the run's samples."""
    ctl = AdaptiveInverseDynamics(nominal.chain, base, beta.copy(), np.zeros(base.count), kd, lam,
                                  nominal.torque_max)
    return run_adaptive(ctl, plant(exc.centre), exc.centre, np.zeros(nominal.dof), exc, rate=rate)


def rms(x) -> list[float]:
    return [round(1000 * float(v), 2) for v in np.sqrt(np.mean(np.asarray(x) ** 2, axis=0))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('robot', choices=('buehgler', 'wall_arm'))
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--held-duration', type=float, default=8.0)
    parser.add_argument('--rate', type=float, default=250.0)
    parser.add_argument('--bandwidth', type=float, default=5.0,
                        help='the adaptation spring on each joint, rad/s (5)')
    parser.add_argument('--kd', type=float, default=20.0)
    parser.add_argument('--lam', type=float, default=20.0)
    parser.add_argument('--plant', choices=('mujoco', 'numpy'), default='mujoco')
    parser.add_argument('--json', help='write the figures here too')
    args = parser.parse_args()
    cpu0 = time.process_time()

    nominal = load_arm_model(args.robot)
    truth = perturbed_arm(nominal, seed=13)
    base = base_parameters(nominal.chain)
    exc, cond = design_excitation(nominal, duration=args.duration, seed=1)
    held_exc, _ = design_excitation(nominal, duration=args.held_duration, seed=101,
                                    candidates=1)
    kd, gamma, lam = gains(nominal, base, exc, args.bandwidth, args.kd, args.lam)
    beta_true, beta_nominal = base.of(truth.theta()), base.of(nominal.theta())

    adaptive = AdaptiveInverseDynamics(nominal.chain, base, beta_nominal.copy(), gamma, kd, lam,
                                       nominal.torque_max)
    plant = plant_maker(args.plant, args.robot, truth, Path(tempfile.mkdtemp()))
    run = run_adaptive(adaptive, plant(exc.centre), exc.centre, np.zeros(nominal.dof), exc,
                       rate=args.rate)
    quarter = len(run.error) // 4
    history = np.array(run.beta)

    def err(b) -> float:
        return float(np.linalg.norm(b - beta_true) / np.linalg.norm(beta_true))

    t, q, qd, tau = run.arrays()
    _, _, phys = identify(nominal, MotionData.from_states(t, q, qd, tau))
    held_run = track(nominal, base, beta_true, held_exc, kd, lam, args.rate, plant)
    held = MotionData.from_states(*held_run.arrays())

    out = {'robot': args.robot, 'base_parameters': base.count, 'condition': round(cond, 1),
           'rate_hz': args.rate, 'duration_s': args.duration, 'bandwidth': args.bandwidth,
           'plant': args.plant, 'held_out_s': args.held_duration,
           'saturated_periods': adaptive.saturated,
           'adaptive_tracking_mrad': {'first_quarter': rms(run.error[:quarter]),
                                      'last_quarter': rms(run.error[-quarter:])},
           'adaptive_error_history': [round(err(b), 4) for b in history[::max(1, len(history)
                                                                              // 10)]],
           'estimates': {}}
    for label, beta in (('nominal', beta_nominal), ('adaptive', history[-1]),
                        ('least squares', phys.beta), ('truth', beta_true)):
        tracked = held_run if label == 'truth' else track(nominal, base, beta, held_exc, kd, lam,
                                                          args.rate, plant)
        out['estimates'][label] = {
            'base_parameter_error': round(err(beta), 4),
            'held_out_torque_rms_nm': [round(float(v), 4)
                                       for v in torque_rms(base, nominal, held, beta)],
            'held_out_tracking_mrad': rms(tracked.error)}
        print(label, json.dumps(out['estimates'][label]), flush=True)
    out['cpu_s'] = round(time.process_time() - cpu0, 1)
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as f:
            json.dump(out, f, indent=1)


if __name__ == '__main__':
    main()
