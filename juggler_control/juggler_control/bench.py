"""Side-by-side timing of the Buehgler's float RNEA pass against the generic serial-chain pass.

    python -m juggler_control.bench

Both compute the same inverse dynamics (a test pins them to 1e-12); the two are timed
interleaved, so both see the same load, and the medians and their ratio are printed.
"""

from __future__ import annotations

import statistics
import timeit

import numpy as np

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.serial_chain_dynamics import SerialChainDynamics


def rnea_times(rounds: int = 15, calls: int = 2000, seed: int = 0) -> tuple[float, float]:
    """Median seconds per inverse_dynamics call: (ArmDynamics, SerialChainDynamics)."""
    fast = ArmDynamics()
    generic = SerialChainDynamics(fast.chain, fast.damping, fast.gravity)
    q, qd, qdd = np.random.default_rng(seed).normal(size=(3, 3))
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(rounds):
        for model, out in ((fast, times[0]), (generic, times[1])):
            out.append(timeit.timeit(lambda: model.inverse_dynamics(q, qd, qdd), number=calls)
                       / calls)
    return statistics.median(times[0]), statistics.median(times[1])


def main() -> None:
    fast, generic = rnea_times()
    print(f'inverse dynamics per call (median): Buehgler float RNEA {fast * 1e6:.1f} us, '
          f'generic serial-chain RNEA {generic * 1e6:.1f} us, ratio {generic / fast:.1f}x')


if __name__ == '__main__':
    main()
