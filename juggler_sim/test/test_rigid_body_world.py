"""The numpy hardware world: eq. (3) impacts with the paddle, the floor, exposures, no MuJoCo."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from juggler_description.serial_chain import geometric_jacobian
from juggler_description.striker_surface import buehgler_paddle
from juggler_interfaces.ballistics import GRAVITY, predict_ball
from juggler_sim.free_running_exposures import FreeRunningExposures
from juggler_sim.rigid_body_world import RigidBodyWorld
from juggler_sim.robots import floor_height

LEVEL = np.array([-1.3009, -1.5708, 0.0])   # the one_ball start: paddle level under (0, 0.45)


def held(world: RigidBodyWorld, q: np.ndarray) -> np.ndarray:
    """The torque that holds the arm at q (gravity + a PD of 40 rad/s, critically damped, on
    each joint's own inertia), from the world's own model. One stiffness for all joints is not
    stable under the world's explicit step (qdd held 2 ms): 20 N m s on joint 3's 0.0046 kg m^2
    is a rate of 4300 / s, and the arm only stayed put while its equilibrium was exact to the
    last bit."""
    inertia = np.diag(world.dynamics.mass_matrix(world.q))
    return (world.dynamics.gravity_torque(world.q)
            + inertia * (1600.0 * (q - world.q) - 80.0 * world.qd))


def test_a_dropped_ball_bounces_off_the_held_paddle_by_eq3():
    world = RigidBodyWorld('buehgler', alpha=0.8)
    world.set_arm_state(LEVEL)
    face = buehgler_paddle(LEVEL)
    drop = 0.5
    start = face.point + (world.radius + drop) * face.normal
    world.spawn_ball(0, start)
    events = []
    while not events:
        events = world.step(held(world, LEVEL), 2)
    [e] = events
    assert e.body == 'paddle'
    assert e.time == pytest.approx(np.sqrt(2 * drop / GRAVITY), abs=2e-3)
    v_in = np.sqrt(2 * GRAVITY * drop)
    assert e.ball_velocity_before[2] == pytest.approx(-v_in, rel=1e-6)
    # eq. (3) with the (nearly still) paddle's point velocity
    n = e.normal
    rel_in = n @ (e.ball_velocity_before - e.body_velocity)
    rel_out = n @ (e.ball_velocity_after - e.body_velocity)
    assert rel_out == pytest.approx(-0.8 * rel_in, rel=1e-9)
    assert np.linalg.norm(e.body_velocity) < 0.05


def test_a_moving_paddle_adds_its_point_velocity():
    world = RigidBodyWorld('buehgler', alpha=0.8)
    q = LEVEL.copy()
    world.set_arm_state(q)
    face = buehgler_paddle(q)
    world.spawn_ball(0, face.point + (world.radius + 0.05) * face.normal)
    events = []
    while not events:   # swing joint 2 up into the falling ball
        events = world.step(held(world, world.q) + np.array([0.0, -30.0, 0.0]), 2)
    [e] = events
    v = geometric_jacobian(world.chain, world.q, e.point)[:3] @ world.qd
    assert np.linalg.norm(e.body_velocity) > 0.1 and np.allclose(e.body_velocity, v, atol=0.05)
    rel_in = e.normal @ (e.ball_velocity_before - e.body_velocity)
    assert e.normal @ (e.ball_velocity_after - e.body_velocity) == pytest.approx(-0.8 * rel_in)


def test_a_missed_ball_lands_on_the_floor_and_comes_to_rest():
    world = RigidBodyWorld('buehgler')
    world.set_arm_state(LEVEL)
    world.spawn_ball(0, [1.0, 1.0, 0.5])   # beside the paddle
    bodies = []
    for _ in range(2000):
        bodies += [e.body for e in world.step(held(world, LEVEL), 2)]
    assert bodies and set(bodies) == {'floor'}
    assert world.resting[0]
    assert world.ball_states().positions[0, 2] == pytest.approx(floor_height('buehgler') + 0.02,
                                                                abs=1e-5)


def test_exposures_free_run_with_the_offset_after_a_common_frame_0():
    ex = FreeRunningExposures(60.0, (0, 3_000_000))
    taken = {0: [], 1: []}
    for t in range(0, 60_000_001, 1_000_000):   # 1 ms physics steps
        for c in ex.due(t):
            taken[c].append(t)
    assert taken[0][:4] == [0, 17_000_000, 34_000_000, 50_000_000]
    assert taken[1][:4] == [0, 20_000_000, 37_000_000, 53_000_000]


def test_the_driver_imports_no_mujoco():
    code = ('import sys, juggler_sim.rigid_body_driver_node; '
            'print("mujoco" in sys.modules)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == 'False'


@pytest.mark.parametrize('robot', ['buehgler', 'wall_arm'])
def test_the_striker_reach_bounds_the_face(robot):
    """Every corner of the face, over s under constant qdd, stays within the bound the world
    skips the face test by (rho + the joints' levers times their turns) of the tool origin."""
    world = RigidBodyWorld(robot)
    reach, fc = world._reach, world._float_chain
    rng = np.random.default_rng(4)
    surface = world.faces[0].surface
    for _ in range(40):
        q0 = np.asarray(world.robot.home_q) + rng.normal(scale=1.0, size=len(world.joint_names))
        qd, qdd = rng.normal(scale=4.0, size=q0.size), rng.normal(scale=200.0, size=q0.size)
        s = 0.004
        tool = np.array(fc.frames(q0).tool_origin)
        bound = reach.rho + float(np.dot(reach.lever, s * (np.abs(qd) + s * np.abs(qdd))))
        for t in np.linspace(0.0, s, 9):
            face = surface(q0 + qd * t + 0.5 * qdd * t * t)
            for u in (-1.0, 1.0):
                for v in (-1.0, 1.0):
                    corner = (face.point + u * face.half_size[0] * face.axes[:, 0]
                              + v * face.half_size[1] * face.axes[:, 1])
                    assert np.linalg.norm(corner - tool) <= bound


def test_skipping_the_unreachable_face_changes_nothing():
    """A swinging arm under dropped balls: the same impacts and the same ball states, bit for
    bit, with the reach skip and with the face tested at every step; and the skip did skip."""
    worlds = [RigidBodyWorld('buehgler', alpha=0.8) for _ in range(2)]
    worlds[1]._reach.MARGIN = np.inf            # every ball near: the face tested every step
    skipped = []
    near = worlds[0]._reach.near
    worlds[0]._reach.near = lambda *a: skipped.append(near(*a)) or skipped[-1]
    events = [[], []]
    for world, log in zip(worlds, events):
        world.set_arm_state(LEVEL)
        for k in range(1500):
            if k % 250 == 0:
                face = buehgler_paddle(world.q)
                world.spawn_ball(0, face.point + (world.radius + 0.3) * face.normal)
            swing = LEVEL + np.array([0.0, 0.15 * np.sin(k * 0.02), 0.1 * np.cos(k * 0.03)])
            log += [(e.time, e.body, e.ball_velocity_after.tolist())
                    for e in world.step(held(world, swing), 2)]
            log.append(world.balls.tolist())
    assert events[0] == events[1]
    assert sum(e[1] == 'paddle' for e in events[0] if isinstance(e, tuple)) >= 5
    flags = [f for step in skipped for f in step]
    assert 0 < flags.count(False) < len(flags)


def test_the_velocity_turns_at_the_end_of_the_touching_step():
    """The contact lasts to the physics step's end (MuJoCo's one-step contact, the observer's
    contact_duration): the ball flies on into the face over that step, then carries eq. (3)'s
    jump at the touch; the event keeps the touch time and the velocities there."""
    world = RigidBodyWorld('buehgler', alpha=0.8)
    world.set_arm_state(LEVEL)
    face = buehgler_paddle(LEVEL)
    world.spawn_ball(0, face.point + (world.radius + 0.3) * face.normal)
    events = []
    while not events:
        w_start = world.balls[0].copy()
        events = world.step(held(world, LEVEL), 1)
    [e] = events
    flown = predict_ball(w_start, world.timestep)
    assert e.time < world.time and e.end_time == pytest.approx(world.time)
    np.testing.assert_allclose(world.balls[0, :3], flown[:3], atol=1e-15)
    np.testing.assert_allclose(world.balls[0, 3:],
                               flown[3:] + e.ball_velocity_after - e.ball_velocity_before,
                               atol=1e-12)
    assert face.normal @ (world.balls[0, :3] - buehgler_paddle(world.q).point) < world.radius
