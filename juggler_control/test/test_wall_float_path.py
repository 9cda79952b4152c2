"""Issue 11: the wall arm's plain-float command path computes what the numpy models compute.

The racket kinematics (``racket_motion``) against ``racket_pose`` / ``racket_jacobian`` and an
independent Jdot_R qd (Richardson-extrapolated differences of J_R), the float RNEA against
``ChainDynamics.rnea``, and the whole task-space command (``pose_reference`` + eq. 8) against the
same controller on the numpy models, on random states around the hitting pose. The wall law's
side: the IK (``solve_ik``) and the joint reference (eq. 3 inverted) against their numpy
formulation, and the hit angles' plain-float Newton (eqs. 16-23) against numpy's.
"""

import numpy as np
import pytest

from juggler_control import wall_law
from juggler_control.bench import wall_command, wall_states
from juggler_control.racket_reference import (
    JointReference,
    PoseReference,
    joint_reference,
    pose_reference,
)
from juggler_control.task_space_control import TaskSpaceController, wall_arm_dynamics
from juggler_description.float_chain import float_chain
from juggler_description.wall_arm_kinematics import (
    NOMINAL_SEED,
    inverse_kinematics,
    racket_jacobian,
    racket_jacobian_dot_qd,
    racket_motion,
    racket_motion_numpy,
    racket_pose,
    solve_ik,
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


def _targets(count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(racket pose reachable at a random q, an IK seed 0.05 rad per joint away from that q)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = NOMINAL_SEED + rng.normal(scale=0.3, size=5)
        out.append((racket_pose(q), q + rng.normal(scale=0.05, size=5)))
    return out


def test_ik_matches_the_numpy_ik():
    for x, seed in _targets(50, 5):
        q, j = solve_ik(x, seed)
        ref = inverse_kinematics(x, seed, float_path=False)
        assert np.max(np.abs(q - ref)) < 1e-12
        assert np.array_equal(inverse_kinematics(x, seed), q)
        assert _rel(j, racket_jacobian(q)) < 1e-12
        assert np.max(np.abs(racket_pose(q) - x)) < 1e-12


def test_joint_reference_matches_the_numpy_formulation():
    """The wall law's eq. (3) inverted: q and qd to 1e-12, qdd to 1e-8 relative (the numpy path
    differences J_R for Jdot_R qd; the float path's is exact)."""
    rng = np.random.default_rng(6)
    for x, seed in _targets(50, 6):
        pose = PoseReference(x, rng.normal(scale=2.0, size=5), rng.normal(scale=20.0, size=5))
        fast, ref = joint_reference(pose, seed), joint_reference(pose, seed, float_path=False)
        assert np.max(np.abs(fast.q - ref.q)) < 1e-12
        assert _rel(fast.qd, ref.qd) < 1e-12
        assert _rel(fast.qdd, ref.qdd) < 1e-8


def _numpy_newton(residual, jacobian, z0, lo, hi, tol=1e-12):
    """The hit angles' Newton as numpy formulated it (np.linalg.solve, np.clip)."""
    z = np.array(z0, dtype=float)
    for _ in range(30):
        r = np.asarray(residual(z), float)
        if float(np.max(np.abs(r))) < tol:
            return z
        z = np.clip(z - np.linalg.solve(np.asarray(jacobian(z), float), r), lo, hi)
    raise wall_law.Unreachable('stalled')


def _numpy_hit_angles(x_hat: float, v_b: np.ndarray, p: wall_law.WallLawParams):
    lo, hi = -p.theta_limit, p.theta_limit
    p_eq = wall_law.equilibrium_product(p)
    ov, oj, pg = wall_law.outgoing_velocity, wall_law.outgoing_jacobian, wall_law.product_gradient
    if p.apex_height is None:
        theta_eq = _numpy_newton(lambda z: [np.prod(ov(v_b, z[0], p.k_h, p.e)) - p_eq],
                                 lambda z: [[pg(v_b, z[0], p.k_h, p.e)[0]]],
                                 [p.theta_ry_bar], [lo], [hi])[0]
        b1 = pg(v_b, theta_eq, p.k_h, p.e)[0]
        return float(np.clip(theta_eq - wall_law.gain_kx(b1, p) * (x_hat - p.x_bd), lo, hi)), p.k_h
    vz_d = np.sqrt(2.0 * p.gravity * (p.apex_height - p.p_h))

    def residual(z, target_p):
        vo = ov(v_b, z[0], z[1], p.e)
        return [vo[0] * vo[1] - target_p, vo[1] - vz_d]

    def jacobian(z):
        return np.vstack([pg(v_b, z[0], z[1], p.e), oj(v_b, z[0], z[1], p.e)[1]])

    box = ([lo, p.k_h_min], [hi, p.k_h_max])
    z_eq = _numpy_newton(lambda z: residual(z, p_eq), jacobian, [p.theta_ry_bar, p.k_h], *box)
    b1 = pg(v_b, *z_eq, p.e)[0]
    d_p = -b1 * wall_law.gain_kx(b1, p) * (x_hat - p.x_bd)
    z = _numpy_newton(lambda z: residual(z, p_eq + d_p), jacobian, z_eq, *box)
    return float(z[0]), float(z[1])


@pytest.mark.parametrize('params', [wall_law.WallLawParams(), wall_law.PAPER])
def test_hit_angles_match_a_numpy_newton(params):
    rng = np.random.default_rng(7)
    solved = 0
    for _ in range(200):
        v_b = np.array([rng.uniform(-1.2, -0.4), rng.uniform(-3.5, -2.5)])
        x_hat = params.x_bd + rng.normal(scale=0.03)
        try:
            ref = _numpy_hit_angles(x_hat, v_b, params)
        except wall_law.Unreachable:
            with pytest.raises(wall_law.Unreachable):
                wall_law.wall_hit_angles(x_hat, v_b, params)
            continue
        got = wall_law.wall_hit_angles(x_hat, v_b, params)
        assert got == pytest.approx(ref, rel=1e-12, abs=1e-14)
        solved += 1
    assert solved > 150


def test_two_by_two_solve_matches_numpy():
    rng = np.random.default_rng(8)
    for _ in range(1000):
        j, r = rng.normal(size=(2, 2)), rng.normal(size=2)
        got = wall_law._solve(j.tolist(), r.tolist())
        assert got == pytest.approx(np.linalg.solve(j, r).tolist(), rel=1e-9, abs=1e-12)
    with pytest.raises(ZeroDivisionError):
        wall_law._solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])
