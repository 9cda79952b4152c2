"""The wall scene's two bounces as MuJoCo produces them: ball-racket e = 0.84 (racket still or
swinging, level or tilted) and ball-wall e_w = 0.91 (Nakashima et al., sec. 5), each within +-0.03,
relative to
the contact-point velocity (eq. 7); the smooth surfaces keep the tangential velocity (Assumption
2)."""

import numpy as np
import pytest
from wall_sim_helpers import racket_surface, servo_torque

from juggler_description.wall_arm_kinematics import inverse_kinematics
from juggler_sim.scene import BALL_RADIUS, WALL_ARM, SceneOptions
from juggler_sim.world import SimWorld

E, E_W = 0.84, 0.91
SPEEDS = (1.0, 2.0, 3.0, 4.0)


def wall_world() -> SimWorld:
    return SimWorld(SceneOptions(robot='wall_arm', n_balls=1, alpha=E, wall_restitution=E_W),
                    spawn_balls=False)


def first_hit(world: SimWorld, body: str, q0, qd0, steps: int = 100):
    t0 = world.time
    for _ in range(steps):
        t = world.time - t0
        hits = [
            e
            for e in world.step(servo_torque(world, q0 + qd0 * (t + 0.001), qd0), 1)
            if e.body == body
        ]
        if hits:
            return hits[0]
    raise AssertionError(f'no {body} impact')


def racket_bounce(speed: float, q0, qd0, tangential: float = 0.3):
    world = wall_world()
    world.set_arm_state(q0, qd0)
    p, n = racket_surface(world)
    v_racket = world.point_velocity(WALL_ARM.striker_body, p)
    t = np.cross(n, [0.0, 1.0, 0.0])
    t /= np.linalg.norm(t)
    # 2 mm gap: the impact comes within a few steps
    world.spawn_ball(0, p + (BALL_RADIUS + 0.002) * n, v_racket - speed * n + tangential * t)
    return first_hit(world, 'racket', q0, qd0), n, t


HOME = np.array(WALL_ARM.home_q)
TILTED = inverse_kinematics(np.array([0.62, -0.22, 0.33, 0.1, np.radians(-15.0)]))


@pytest.mark.parametrize('q0', [HOME, TILTED], ids=['level', 'tilted'])
@pytest.mark.parametrize('rate', [0.0, 1.5, -1.5], ids=['still', 'moving+', 'moving-'])
def test_racket_restitution_is_084(q0, rate):
    qd0 = np.array([0.0, rate, 0.0, 0.0, 0.0])
    measured = []
    for speed in SPEEDS:
        ev, n, t = racket_bounce(speed, q0, qd0)
        assert ev.geom == 'racket' and ev.ended
        assert np.allclose(ev.normal, n, atol=2e-3 + 0.01 * abs(rate))
        rel_before = ev.ball_velocity_before - ev.body_velocity
        rel_after = ev.ball_velocity_after - ev.body_velocity_after
        assert n @ rel_before == pytest.approx(-speed, abs=0.05)
        if rate:
            assert abs(n @ ev.body_velocity) > 0.5
        assert t @ rel_after == pytest.approx(t @ rel_before, abs=0.02)   # frictionless face
        measured.append(ev.restitution())
    print(f'racket rate={rate}: e = {np.round(measured, 4)}')
    assert np.all(np.abs(np.array(measured) - E) < 0.03), measured


@pytest.mark.parametrize('tangential', [(0.0, 0.0), (0.5, -1.0)], ids=['normal', 'oblique'])
def test_wall_restitution_is_091(tangential):
    measured = []
    for speed in SPEEDS:
        world = wall_world()
        vy, vz = tangential
        world.spawn_ball(0, [0.9 - BALL_RADIUS - 0.002, -0.25, 0.8], [speed, vy, vz])
        ev = first_hit(world, 'wall', HOME, np.zeros(5))
        assert ev.geom == 'wall' and ev.ended and np.allclose(ev.normal, [-1, 0, 0], atol=1e-9)
        assert ev.ball_velocity_before[0] == pytest.approx(speed, abs=1e-6)
        assert ev.ball_velocity_after[1] == pytest.approx(vy, abs=1e-6)          # smooth wall
        assert ev.ball_velocity_after[2] == pytest.approx(ev.ball_velocity_before[2], abs=0.02)
        measured.append(ev.restitution())
    print(f'wall {tangential}: e_w = {np.round(measured, 4)}')
    assert np.all(np.abs(np.array(measured) - E_W) < 0.03), measured
