"""Issue 11: the wall arm's plain-float command path computes what the numpy models compute.

The racket kinematics (``racket_motion``) against ``racket_pose`` / ``racket_jacobian`` and an
independent Jdot_R qd (Richardson-extrapolated differences of J_R), the float RNEA against
``ChainDynamics.rnea``, and the whole task-space command (``pose_reference`` + eq. 8) against the
same controller on the numpy models, on random states around the hitting pose.
"""

import numpy as np
import pytest

from juggler_control.bench import wall_command, wall_states
from juggler_control.racket_reference import JointReference, pose_reference
from juggler_control.task_space_control import TaskSpaceController, wall_arm_dynamics
from juggler_description.float_chain import float_chain
from juggler_description.wall_arm_kinematics import (
    NOMINAL_SEED,
    racket_jacobian_dot_qd,
    racket_motion,
    racket_motion_numpy,
)


def _states(count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [(NOMINAL_SEED + rng.normal(scale=0.5, size=5), rng.normal(scale=3.0, size=5),
             rng.normal(scale=20.0, size=5)) for _ in range(count)]


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def test_racket_motion_matches_the_numpy_kinematics():
    for q, qd, _ in _states(50, 1):
        fast, ref = racket_motion(q, qd), racket_motion_numpy(q, qd)
        assert _rel(fast.x, ref.x) < 1e-12
        assert _rel(fast.jacobian, ref.jacobian) < 1e-12
        # Independent Jdot_R qd: differences of J_R with the O(eps^2) error extrapolated away
        # (its own error ~1e-10 here); the numpy function's single difference is off by ~3e-9.
        coarse = racket_jacobian_dot_qd(q, qd, eps=1e-4)
        fine = racket_jacobian_dot_qd(q, qd, eps=5e-5)
        assert _rel(fast.jdot_qd, (4.0 * fine - coarse) / 3.0) < 1e-9
        assert _rel(fast.jdot_qd, ref.jdot_qd) < 1e-8


def test_float_rnea_matches_the_numpy_rnea():
    fast, ref = wall_arm_dynamics(), wall_arm_dynamics(float_path=False)
    for q, qd, qdd in _states(50, 2):
        for gravity in (True, False):
            assert _rel(fast.rnea(q, qd, qdd, gravity), ref.rnea(q, qd, qdd, gravity)) < 1e-12
        assert _rel(fast.inverse_dynamics(q, qd, qdd), ref.inverse_dynamics(q, qd, qdd)) < 1e-12


def test_kept_frames_follow_the_configuration():
    """The frames kept for the last q are never those of another q (one array changed in
    place included)."""
    fc = float_chain(wall_arm_dynamics().chain)
    q = NOMINAL_SEED.copy()
    first = fc.frames(q).tool_origin
    q[1] += 0.3
    moved = fc.frames(q).tool_origin
    assert moved != first
    assert fc.frames(NOMINAL_SEED).tool_origin == first


def test_task_space_command_matches_the_numpy_formulation():
    """What torque_controller does per command: the same torques to ~1e-9 relative (the numpy
    path's differenced Jdot_R qd is the difference), unclipped and clipped."""
    fast_ctl, ref_ctl = TaskSpaceController(), TaskSpaceController(float_path=False)
    fast_cmd, ref_cmd = wall_command(True), wall_command(False)
    for q, qd, (q_r, qd_r, qdd_r) in wall_states(100, 4):
        ref = JointReference(q_r, qd_r, qdd_r)
        fast_pose = pose_reference(ref, fast_ctl.arm)
        ref_pose = pose_reference(ref, ref_ctl.arm, racket_motion_numpy)
        u = ref_ctl.pd_input(ref_pose.x, ref_pose.xd, ref_pose.xdd, racket_motion_numpy(q, qd).x,
                             racket_motion_numpy(q, qd).jacobian @ qd)
        assert _rel(fast_pose.xdd, ref_pose.xdd) < 1e-8
        assert _rel(fast_ctl.compensator(q, qd, u), ref_ctl.compensator(q, qd, u)) < 1e-9
        fast_tau, ref_tau = fast_cmd(q, qd, (q_r, qd_r, qdd_r)), ref_cmd(q, qd, (q_r, qd_r, qdd_r))
        assert fast_tau == pytest.approx(ref_tau, rel=1e-9, abs=1e-9 * np.max(np.abs(ref_tau)))
