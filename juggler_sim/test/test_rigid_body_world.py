"""The numpy hardware world: eq. (3) impacts with the paddle, the floor, exposures, no MuJoCo."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from juggler_description.serial_chain import geometric_jacobian
from juggler_description.striker_surface import buehgler_paddle
from juggler_interfaces.ballistics import GRAVITY
from juggler_sim.free_running_exposures import FreeRunningExposures
from juggler_sim.rigid_body_world import RigidBodyWorld
from juggler_sim.robots import floor_height

LEVEL = np.array([-1.3009, -1.5708, 0.0])   # the one_ball start: paddle level under (0, 0.45)


def held(world: RigidBodyWorld, q: np.ndarray) -> np.ndarray:
    """The torque that holds the arm at q (gravity + a stiff PD), from the world's own model."""
    return world.dynamics.gravity_torque(world.q) + 400.0 * (q - world.q) - 20.0 * world.qd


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
