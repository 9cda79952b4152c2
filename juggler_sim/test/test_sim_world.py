"""SimWorld: (d) determinism, (e) impact events, ball parking/spawning, torque clamping."""

import numpy as np
import pytest
from sim_helpers import paddle_frame, servo_torque

from juggler_sim.scene import BALL_RADIUS, SceneOptions
from juggler_sim.world import SimWorld

G = 9.81


def run_truth(seed, seconds=2.0, n_balls=2):
    """A 2 s run with the arm swinging and balls bouncing; ball truth at every 2 ms tick."""
    world = SimWorld(SceneOptions(n_balls=n_balls), seed=seed, ball_start_jitter=0.01)
    q0 = np.array(world.robot.home_q)
    truth, events = [], []
    for k in range(int(seconds / 0.002)):
        t = world.time
        q_ref = q0 + np.array([0.2 * np.sin(3 * t), 0.1 * np.sin(7 * t), 0.3 * np.sin(5 * t)])
        events += world.step(servo_torque(world, q_ref), 2)
        s = world.ball_states()
        truth.append(np.hstack([s.positions, s.velocities]))
    return np.array(truth), events, world


def test_same_seed_same_truth_bitwise():
    a, ev_a, _ = run_truth(seed=5)
    b, ev_b, _ = run_truth(seed=5)
    assert np.array_equal(a, b)  # bitwise
    assert len(ev_a) == len(ev_b) > 0
    assert [(e.ball_id, e.time, e.body) for e in ev_a] == [
        (e.ball_id, e.time, e.body) for e in ev_b
    ]
    c, _, _ = run_truth(seed=6)
    assert not np.array_equal(a, c)  # the seed matters (start jitter)


def test_drop_on_still_paddle_reports_eq3_velocities():
    world = SimWorld(SceneOptions(n_balls=1, alpha=0.8), spawn_balls=False)
    q0 = np.array(world.robot.home_q)
    origin, n, z = paddle_frame(world)
    p = origin + 0.05 * n + 0.4 * z
    h = 0.3
    world.spawn_ball(0, p + (BALL_RADIUS + h) * n, (0.2, -0.1, 0.0))
    events = []
    while not events and world.time < 1.0:
        events = world.step(servo_torque(world, q0), 1)
    (ev,) = events
    assert ev.body == 'paddle' and ev.geom == 'paddle' and ev.other_ball_id == -1 and ev.ended
    assert ev.time == pytest.approx(np.sqrt(2 * h / G), abs=0.002)
    # before: free fall from rest (vertical) plus the horizontal drift
    assert ev.ball_velocity_before[:2] == pytest.approx([0.2, -0.1], abs=1e-9)
    assert ev.ball_velocity_before[2] == pytest.approx(-np.sqrt(2 * G * h), abs=0.02)
    assert np.allclose(ev.normal, n, atol=1e-3)
    # contact point on the paddle surface below the ball centre
    assert (ev.point - origin) @ n == pytest.approx(0.05, abs=0.004)
    # eq. (3): b' = b + (1 + alpha) n n^T (v - b), v = paddle point velocity
    b, v = ev.ball_velocity_before, ev.body_velocity
    expected = b + 1.8 * n * (n @ (v - b))
    assert np.allclose(ev.ball_velocity_after, expected, atol=0.02)
    # tangential velocity unchanged (frictionless paddle contact)
    tang = lambda w: w - n * (n @ w)  # noqa: E731
    assert np.allclose(tang(ev.ball_velocity_after), tang(b), atol=1e-3)
    assert ev.end_time - ev.time <= 0.003
    assert ev.restitution() == pytest.approx(0.8, abs=0.005)


def test_floor_and_ball_ball_impacts():
    world = SimWorld(SceneOptions(n_balls=3, floor_restitution=0.7, ball_restitution=0.8),
                     spawn_balls=False)
    q0 = np.array(world.robot.home_q)
    # ball 0 falls 0.3 m onto the floor (z = -0.6) away from the arm
    world.spawn_ball(0, (1.0, 1.0, -0.6 + BALL_RADIUS + 0.3))
    # balls 1 and 2 meet head-on in the air (same height, same gravity)
    world.spawn_ball(1, (0.8, -0.8, 0.8), (1.0, 0.0, 0.0))
    world.spawn_ball(2, (1.0, -0.8, 0.8), (-1.0, 0.0, 0.0))
    events = []
    for _ in range(300):
        events += world.step(servo_torque(world, q0), 1)
    floor = [e for e in events if e.body == 'floor']
    balls = [e for e in events if e.body == 'ball']
    assert floor[0].ball_id == 0 and floor[0].geom == 'floor'
    assert floor[0].ball_velocity_before[2] == pytest.approx(-np.sqrt(2 * G * 0.3), abs=0.02)
    assert np.allclose(floor[0].normal, [0, 0, 1])
    assert np.array_equal(floor[0].body_velocity, np.zeros(3))
    assert floor[0].restitution() == pytest.approx(0.7, abs=0.02)
    assert sorted((e.ball_id, e.other_ball_id) for e in balls) == [(1, 2), (2, 1)]
    e1 = next(e for e in balls if e.ball_id == 1)
    assert np.allclose(e1.normal, [-1, 0, 0], atol=1e-3)
    # equal masses, restitution 0.8: v1' = (1-e)/2 v1 + (1+e)/2 v2 along the line of centres
    assert e1.ball_velocity_after[0] == pytest.approx(0.1 * 1.0 + 0.9 * -1.0, abs=0.02)
    assert e1.restitution() == pytest.approx(0.8, abs=0.01)


def test_resting_contact_is_reported_once_with_ended_false():
    world = SimWorld(SceneOptions(n_balls=1), spawn_balls=False, max_contact_duration=0.05)
    world.spawn_ball(0, (1.0, 1.0, -0.6 + BALL_RADIUS + 0.0005))
    events = []
    for _ in range(400):
        events += world.step([0.0, 0.0, 0.0], 1)
    floor = [e for e in events if e.body == 'floor']
    assert floor and floor[-1].ended is False
    assert len([e for e in floor if not e.ended]) == 1


def test_parked_ball_is_frozen_and_out_of_contacts():
    world = SimWorld(SceneOptions(n_balls=2))
    world.park_ball(1)
    s0 = world.ball_states()
    assert list(s0.active) == [True, False]
    for _ in range(500):
        world.step([0.0, 0.0, 0.0], 2)
    s1 = world.ball_states()
    assert np.array_equal(s1.positions[1], s0.positions[1])
    assert np.array_equal(s1.velocities[1], np.zeros(3))
    assert s1.positions[0][2] < s0.positions[0][2]  # ball 0 fell
    # a parked ball can be brought back and falls again
    world.spawn_ball(1, (0.5, 0.5, 0.5), (0.0, 0.0, 1.0))
    world.step([0.0, 0.0, 0.0], 100)
    s2 = world.ball_states()
    assert s2.active[1]
    assert s2.velocities[1][2] == pytest.approx(1.0 - G * 0.1, abs=0.01)
    with pytest.raises(ValueError):
        world.perturb_ball(5, (0, 0, 1))


def test_perturb_and_reset_balls():
    world = SimWorld(SceneOptions(n_balls=1))
    world.perturb_ball(0, (0.5, 0.0, 0.0))
    assert np.array_equal(world.ball_states().velocities[0], [0.5, 0.0, 0.0])
    world.step([0, 0, 0], 10)
    world.reset_balls()
    s = world.ball_states()
    assert np.array_equal(s.positions[0], world.ball_start_position(0))
    assert np.array_equal(s.velocities[0], np.zeros(3))


def test_torques_are_clamped_to_limits_and_reported():
    world = SimWorld(SceneOptions(n_balls=1))
    world.step([100.0, -100.0, 40.0], 1)
    assert np.array_equal(world.joint_state().tau, [60.0, -60.0, 15.0])
    with pytest.raises(ValueError):
        world.step([0.0, np.nan, 0.0])
    with pytest.raises(ValueError):
        world.step([0.0, 0.0])
    js = world.joint_state()
    assert js.names == ('joint1', 'joint2', 'joint3') and js.q.shape == (3,)


def test_spawn_during_another_balls_contact_then_the_contact_ends():
    """A ball spawned while another one touches the paddle (the two-juggle's release at the first
    ball's impact): the open contact is matched again next step, not read at a stale index."""
    world = SimWorld(SceneOptions(n_balls=2, alpha=0.8), spawn_balls=False)
    q0 = np.array(world.robot.home_q)
    origin, n, z = paddle_frame(world)
    p = origin + 0.05 * n + 0.4 * z
    world.spawn_ball(0, p + (BALL_RADIUS + 0.3) * n, (0.0, 0.0, 0.0))
    while world.data.ncon == 0 and world.time < 1.0:
        world.step(servo_torque(world, q0), 1)
    assert world.data.ncon > 0
    world.spawn_ball(1, p + 0.2 * z + (BALL_RADIUS + 0.5) * n, (0.0, 0.0, 0.0))
    events = []
    for _ in range(200):
        events += world.step(servo_torque(world, q0), 1)
    assert [e.ball_id for e in events if e.body == 'paddle'][:1] == [0]
