"""(b) The paddle's coefficient of restitution, measured as MuJoCo produces it.

Normal impacts at 1-4 m/s relative speed, paddle held still or swinging on joint 2 (so that the
paddle surface moves along its normal at ~0.9 m/s at the impact), for alpha 0.8 and 0.5. The
restitution is taken relative to the paddle's contact-point velocity before and after (eq. 3).
"""

import numpy as np
import pytest
from sim_helpers import paddle_frame, servo_torque

from juggler_sim.scene import BALL_RADIUS, SceneOptions
from juggler_sim.world import SimWorld

DG, S2 = 0.05, 0.45


def measure(alpha: float, speed: float, q2_rate: float):
    world = SimWorld(SceneOptions(n_balls=1, alpha=alpha), spawn_balls=False)
    q0 = np.array(world.robot.home_q)
    qd0 = np.array([0.0, q2_rate, 0.0])
    world.set_arm_state(q0, qd0)
    origin, n, z = paddle_frame(world)
    p = origin + DG * n + S2 * z
    v_paddle = world.point_velocity(world.robot.striker_body, p)
    # 2 mm gap: the impact happens within a few steps, the paddle barely moves meanwhile
    world.spawn_ball(0, p + (BALL_RADIUS + 0.002) * n, v_paddle - speed * n)
    t0 = world.time
    for _ in range(100):
        t = world.time - t0
        events = world.step(servo_torque(world, q0 + qd0 * (t + 0.001), qd0), 1)
        hits = [e for e in events if e.body == 'paddle']
        if hits:
            return hits[0], n
    raise AssertionError('no paddle impact')


@pytest.mark.parametrize('alpha', [0.8, 0.5])
@pytest.mark.parametrize('q2_rate', [0.0, 2.0, -2.0], ids=['still', 'moving+', 'moving-'])
def test_restitution_matches_alpha(alpha, q2_rate):
    measured = []
    for speed in (1.0, 2.0, 3.0, 4.0):
        ev, n = measure(alpha, speed, q2_rate)
        assert ev.ball_id == 0 and ev.geom == 'paddle' and ev.ended
        assert np.allclose(ev.normal, n, atol=1e-3 + 0.005 * abs(q2_rate))  # paddle turned
        rel = n @ (ev.ball_velocity_before - ev.body_velocity)
        assert rel == pytest.approx(-speed, abs=0.05)
        if q2_rate:
            assert abs(n @ ev.body_velocity) > 0.8
        measured.append(ev.restitution())
    print(f'alpha={alpha} q2_rate={q2_rate}: e = {np.round(measured, 4)}')
    assert np.all(np.abs(np.array(measured) - alpha) < 0.03), measured
    # in fact MuJoCo's one-step bounce is far tighter than the +-0.03 the brief asks
    assert np.all(np.abs(np.array(measured) - alpha) < 0.005), measured
