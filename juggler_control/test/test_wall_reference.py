"""The wall law as a racket reference (wall_reference.py, racket_reference.py, racket_recoil.py):
eq. (3) round trip, the smoothstep ramp, the racket-surface offset of eq. (11), derivatives along a
flight, the ready pose, and the effective restitution of a recoiling racket."""

import math

import numpy as np
import pytest

from juggler_control.impact_model import predict_ball
from juggler_control.racket_recoil import effective_restitution, racket_effective_mass
from juggler_control.racket_reference import (
    JointReference,
    PoseReference,
    joint_reference,
    pose_reference,
)
from juggler_control.wall_law import WallLaw, WallLawParams
from juggler_control.wall_reference import FlightRamp, ReferenceConfig, WallReference, smoothstep
from juggler_description.wall_arm_kinematics import (
    NOMINAL_SEED,
    inverse_kinematics,
    normal_from_angles,
    racket_pose,
)

P = WallLawParams(ball_radius=0.02)
OFFSET = 0.02 + 0.0015


def test_eq3_round_trip_joint_pose_joint():
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = NOMINAL_SEED + rng.normal(scale=0.2, size=5)
        ref = JointReference(q, rng.normal(size=5), rng.normal(size=5))
        pose = pose_reference(ref)
        back = joint_reference(pose, q + 0.01)
        for a, b, tol in (
            (back.q, ref.q, 1e-9),
            (back.qd, ref.qd, 1e-9),
            (back.qdd, ref.qdd, 1e-7),
        ):
            assert np.max(np.abs(a - b)) < tol        # qdd: Jdot qd is a central difference
        assert racket_pose(back.q) == pytest.approx(pose.x, abs=1e-9)


def test_smoothstep_and_ramp():
    assert smoothstep(0.0) == (0.0, 0.0, 0.0) and smoothstep(1.0) == (1.0, 0.0, 0.0)
    s = np.linspace(0.001, 0.999, 200)
    vals = np.array([smoothstep(x) for x in s])
    assert np.allclose(np.gradient(vals[:, 0], s)[1:-1], vals[1:-1, 1], atol=1e-3)
    assert np.allclose(np.gradient(vals[:, 1], s)[1:-1], vals[1:-1, 2], atol=2e-2)
    assert vals[:, 1].max() == pytest.approx(1.875, abs=1e-3)
    ramp = FlightRamp(0.1, [0.0])
    ramp.start(1.0)
    assert ramp(1.0, [2.0])[0] == pytest.approx([0.0])
    v, vd, _ = ramp(1.05, [2.0])
    assert v == pytest.approx([1.0]) and vd == pytest.approx([2.0 * 1.875 / 0.1])
    assert ramp(1.2, [2.0])[0] == pytest.approx([2.0])
    with pytest.raises(ValueError):
        FlightRamp(0.0, [0.0])


def flight(p0, v0, times):
    return [predict_ball(np.concatenate([p0, v0]), t) for t in times]


def test_racket_face_meets_the_ball_centre_on_the_hitting_plane():
    """Along a paddle-phase flight falling onto the racket: at z_b = p_h, the ball centre is d along
    the
    commanded normal from the racket centre (eq. 11 + the surface offset), once the ramp is over."""
    ref = WallReference(WallLaw(P), config=ReferenceConfig(trim_gain=0.0, ball_mass=0.0))
    p0, v0 = np.array([0.66, -0.24, 0.80]), np.array([0.02, -0.01, 0.0])
    t_hit = math.sqrt(2 * (0.80 - P.p_h) / P.gravity)
    for t in np.arange(0.0, t_hit, 0.002):
        w = predict_ball(np.concatenate([p0, v0]), t)
        pose = ref.pose(t, w[:3], w[3:])
    w = predict_ball(np.concatenate([p0, v0]), t_hit)
    pose = ref.pose(t_hit, w[:3], w[3:])
    n = normal_from_angles(*pose.x[3:])
    assert w[2] == pytest.approx(P.p_h, abs=1e-9)
    assert pose.x[:3] + OFFSET * n == pytest.approx(w[:3], abs=1e-3)
    cmd = ref.command
    assert pose.x[3:] == pytest.approx([cmd.theta_rx, cmd.theta_ry], abs=1e-9)
    assert pose.xd[:3] == pytest.approx([0.0, w[4], -cmd.k_h * w[5]], abs=1e-9)   # eq. (13)


def test_reference_derivatives_are_consistent_along_a_flight():
    ref = WallReference(WallLaw(P), config=ReferenceConfig(trim_gain=0.0, ball_mass=0.0))
    p0, v0 = np.array([0.64, -0.26, 0.40]), np.array([0.0, 0.02, 2.8])
    h = 1e-3
    times = np.arange(0.0, 0.5, h)
    poses = [ref.pose(t, w[:3], w[3:]) for t, w in zip(times, flight(p0, v0, times))]
    x = np.array([p.x for p in poses])
    xd = np.array([p.xd for p in poses])
    xdd = np.array([p.xdd for p in poses])
    assert np.max(np.abs(np.gradient(x, h, axis=0) - xd)[2:-2]) < 2e-3
    # the ramp's acceleration is continuous but not smooth at its end: O(h) there
    assert np.max(np.abs(np.gradient(xd, h, axis=0) - xdd)[2:-2]) < 1.0


def test_ready_pose_without_a_ball_or_after_a_drop():
    ref = WallReference(WallLaw(P))
    ready = ref.pose(0.0, None, None)
    assert ready.x == pytest.approx([P.x_bd, P.y_bd, P.p_h - OFFSET, 0.0, 0.0])
    assert not ref.tracking
    dropped = ref.pose(0.0, np.array([0.6, -0.2, 0.2]), np.array([0.0, 0.0, -3.0]))
    assert dropped.x == pytest.approx(ready.x)
    jref, pose = ref.joint(0.0, None, None)
    assert racket_pose(jref.q) == pytest.approx(ready.x, abs=1e-9) and not jref.qd.any()


def test_racket_recoil_effective_restitution():
    q = inverse_kinematics(np.array([0.65, -0.25, 0.33, 0.0, math.radians(-13.4)]))
    mass = racket_effective_mass(q)
    assert 0.3 < mass < 1.0                                      # light wrist: ~0.51 kg
    e_eff = effective_restitution(0.84, 0.0027, mass)
    assert e_eff == pytest.approx(0.830, abs=0.002)
    assert effective_restitution(0.84, 0.0, mass) == pytest.approx(0.84, abs=1e-15)
    # momentum check: ball m, racket M_eff, restitution e relative to the racket after
    m, u = 0.0027, -3.3
    du_ball = -(1 + 0.84) * u * mass / (mass + m)
    assert u + du_ball == pytest.approx(u - (1 + e_eff) * u)


def test_pose_reference_type():
    ref = WallReference(WallLaw(P))
    assert isinstance(ref.pose(0.0, None, None), PoseReference)


def _wall_flight_state(t: float, vx: float, vz: float, x0: float = 0.65, y0: float = -0.25):
    """A ball leaving the hitting plane at (x0, y0) toward the wall (met by the centre at l - r)."""
    t_wall = (P.l - P.ball_radius - x0) / vx
    if t < t_wall:
        x, dx = x0 + vx * t, vx
    else:
        x, dx = P.l - P.ball_radius - P.e_w * vx * (t - t_wall), -P.e_w * vx
    return (np.array([x, y0, P.p_h + vz * t - 0.5 * P.gravity * t * t]),
            np.array([dx, 0.0, vz - P.gravity * t]))


def test_trim_once_per_wall_flight_from_the_ball_past_the_wall():
    """The trim measures the hit point and apex from the last estimate of the ball past the wall and
    falling, once per flight: unsettled post-impact estimates that make the predicted time to the
    hit
    jump twice (two "new flights" within 4 ms of a hit) must not trim again."""
    from juggler_control.wall_law import predict_hit
    from juggler_interfaces.ballistics import apex_height
    gain, step = 0.3, 0.02
    ref = WallReference(WallLaw(P, wall_phase=True),
                        config=ReferenceConfig(trim_gain=gain, trim_step=step, ball_mass=0.0))
    vx, vz = 0.8, math.sqrt(2 * P.gravity * (0.80 - P.p_h))
    T = 2 * vz / P.gravity
    for t in np.arange(0.002, T - 0.003, 0.002):
        p_b, v_b = _wall_flight_state(t, vx, vz)
        ref.pose(t, p_b, v_b)
    expected_pred = predict_hit(p_b, v_b, ref.law.params)
    err = np.array([expected_pred.position[0] - P.x_bd, expected_pred.position[1] - P.y_bd,
                    apex_height(p_b[2], v_b[2], P.gravity) - P.apex_height])
    # after the hit: one unsettled estimate (rising too slowly: the wall ahead, a hit 0.42 s away at
    # x = 0.78, reachable), then good ones (0.60 s away: a second "new flight")
    p_b, v_b = _wall_flight_state(0.004, vx, vz)
    ref.pose(T + 0.004, p_b, v_b * np.array([1.0, 1.0, 0.7]))
    trim_after_first = ref.trim.copy()
    np.testing.assert_allclose(trim_after_first, -gain * np.clip(err, -step, step), atol=1e-12)
    for k, t in enumerate(np.arange(0.006, 0.1, 0.002)):
        p_b, v_b = _wall_flight_state(t, vx, vz)
        ref.pose(T + t, p_b, v_b)
    np.testing.assert_array_equal(ref.trim, trim_after_first)
