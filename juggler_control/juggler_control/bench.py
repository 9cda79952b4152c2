"""Side-by-side timings of the controllers' plain-float fast paths against the numpy models.

    python -m juggler_control.bench

- the Buehgler's float RNEA pass against the generic serial-chain pass (wall time, timeit);
- the wall arm's task-space command (issue 11): what ``torque_controller`` does per command with
  ``control_space: task``, ``pose_reference`` of the joint reference then
  ``TaskSpaceController.torque``, on the plain-float path against the same controller on the
  numpy models (``float_path=False``, the formulation before issue 11's work). CPU time
  (``time.process_time``), so the machine's load matters less.

Each pair computes the same thing (tests pin them together); the two are timed interleaved, so
both see the same load, and the medians and their ratio are printed.
"""

from __future__ import annotations

import statistics
import time
import timeit
from collections.abc import Callable

import numpy as np

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.racket_reference import JointReference, pose_reference
from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_control.task_space_control import TaskSpaceController
from juggler_description.wall_arm_kinematics import (
    NOMINAL_SEED,
    racket_motion,
    racket_motion_numpy,
)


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


def wall_command(float_path: bool) -> Callable[[np.ndarray, np.ndarray, tuple], np.ndarray]:
    """One task-space torque command as ``torque_controller`` makes it, on either path."""
    ctl = TaskSpaceController(float_path=float_path)
    motion = racket_motion if float_path else racket_motion_numpy

    def command(q: np.ndarray, qd: np.ndarray, ref: tuple) -> np.ndarray:
        pose = pose_reference(JointReference(*ref), ctl.arm, motion)
        return ctl.torque(q, qd, pose.x, pose.xd, pose.xdd)
    return command


def wall_states(count: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray, tuple]]:
    """(q, qd, joint reference) around the nominal hitting pose, at juggling rates."""
    rng = np.random.default_rng(seed)
    return [(NOMINAL_SEED + rng.normal(scale=0.2, size=5), rng.normal(scale=2.0, size=5),
             (NOMINAL_SEED + rng.normal(scale=0.2, size=5), rng.normal(scale=2.0, size=5),
              rng.normal(scale=20.0, size=5))) for _ in range(count)]


def wall_command_times(rounds: int = 15, calls: int = 200, seed: int = 0) -> tuple[float, float]:
    """Median CPU seconds per wall-arm task-space command: (float path, numpy path)."""
    states = wall_states(calls, seed)
    paths = (wall_command(True), wall_command(False))
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(rounds):
        for command, out in zip(paths, times):
            start = time.process_time()
            for q, qd, ref in states:
                command(q, qd, ref)
            out.append((time.process_time() - start) / calls)
    return statistics.median(times[0]), statistics.median(times[1])


def main() -> None:
    fast, generic = rnea_times()
    print(f'inverse dynamics per call (median): Buehgler float RNEA {fast * 1e6:.1f} us, '
          f'generic serial-chain RNEA {generic * 1e6:.1f} us, ratio {generic / fast:.1f}x')
    fast, generic = wall_command_times()
    print(f'wall arm task-space command, CPU per command (median): plain floats '
          f'{fast * 1e6:.0f} us, numpy models {generic * 1e6:.0f} us, ratio {generic / fast:.1f}x')


if __name__ == '__main__':
    main()
