"""Tracking error of the torque controller on a (perturbed) simulated arm, per controller file.

    .venv/bin/python scripts/excitation_tracking.py ROBOT SIM_ARM.yaml [DATASHEET.yaml | "" ...]

Runs a held-out excitation (seed 7, 8 s) through the simulator and torque-controller processes
(``juggler_bringup.calibrate.live_excitation``, lockstep), the simulator given SIM_ARM (the rig's
arm, e.g. ``juggler calibrate perturb``'s arm_truth.yaml), the controller each DATASHEET in turn
("" = the packaged nominal one); prints the RMS and max of q - q_ref per joint (mrad).
"""

from __future__ import annotations

import sys

import numpy as np

from juggler_bringup.calibrate import live_excitation
from juggler_control.arm_parameter_file import load_arm_model
from juggler_control.excitation_trajectory import design_excitation


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    robot, sim_arm, files = argv[0], argv[1], argv[2:]
    nominal = load_arm_model(robot)
    excitation, _ = design_excitation(nominal, duration=8.0, seed=7)
    for datasheet in files:
        t, q, _, _ = live_excitation(robot, nominal, excitation, {'arm_parameters': sim_arm},
                                     datasheet=datasheet)
        e = q - excitation.sample(t)[0]
        rms = np.round(1000 * np.sqrt((e**2).mean(0)), 2).tolist()
        print(f'{datasheet or "nominal"}: RMS {rms} mrad, max '
              f'{np.round(1000 * np.abs(e).max(0), 1).tolist()} mrad', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
