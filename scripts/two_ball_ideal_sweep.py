"""The two-juggle with an ideal paddle (no ROS): 20 release phases, with and without phase
regulation.

    .venv/bin/python scripts/two_ball_ideal_sweep.py [SECONDS]

Ball 0 juggled at its fixed point, ball 1 released at rest at its apex at phase differences k / 20
(0 = in phase, 0.5 = anti-phase); prints each run's last anti-phase error and how many of the 20
end within 0.1 period of anti-phase, for phase_gain 1 and 0 (the pure eqs. 15-16 law).
"""

from __future__ import annotations

import sys

import numpy as np

from juggler_bringup.harness.two_ball_ideal_sim import released_pair_run
from juggler_control.two_juggle import PhaseRegulation, TwoJuggleLaw, blade_apex_positions


def main() -> int:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    positions = blade_apex_positions((0.0, 0.45), 0.2)
    for gain in (1.0, 0.0):
        law = TwoJuggleLaw.at(positions, regulation=PhaseRegulation(gain=gain))
        finals, lost = [], 0
        for k in range(20):
            run = released_pair_run(law, k / 20, seconds)
            err = np.abs(run.anti_phase_errors())
            finals.append(err[-1])
            lost += bool(run.lost)
            print(
                f"phase gain {gain:g}, release {k / 20:.2f}: {len(run.impacts)} impacts, lost "
                f"{run.lost or 'none'}, "
                f"last |error| {err[-1]:.3f} period",
                flush=True,
            )
        f = np.array(finals)
        print(
            f"phase gain {gain:g}: {int((f <= 0.1).sum())} of 20 within 0.1 period of anti-phase "
            f"after {seconds:g} s "
            f"(median last |error| {np.median(f):.3f}), {lost} runs lost a ball",
            flush=True,
        )
    return 0


if __name__ == '__main__':
    sys.exit(main())
