"""Benchmark of the simulator core: physics steps/s and stereo render pairs/s (medians over
repeats).

Run ``python -m juggler_sim.bench [--repeats 5] [--steps 20000] [--pairs 100] [--balls 2]``;
``--rigid-body N``: instead, the rigid_body driver's world (``RigidBodyWorld.step`` of one 2 ms
control period, a PD-driven swinging arm, a ball dropped past the paddle every 0.6 s), CPU time
per call (``time.process_time``), median and mean over N calls, both robots.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass

import numpy as np

from juggler_sim.scene import SceneOptions
from juggler_sim.stereo_rig import StereoRenderer
from juggler_sim.world import SimWorld


@dataclass
class BenchResult:
    """Medians over the repeats."""

    steps_per_s: float            # SimWorld.step, 2 physics steps per call (500 Hz control)
    servo_steps_per_s: float      # the same plus a Python PD servo computed every call
    raw_steps_per_s: float        # bare mujoco.mj_step on the same model
    pairs_per_s: float            # StereoRenderer.render_pair (both 640x480 images)


def bench_physics(n_balls: int = 2, steps: int = 20000, repeats: int = 5
                  ) -> tuple[float, float, float]:
    """Median physics steps/s: ``SimWorld.step`` with a fixed torque, the same with a Python PD
    servo computed every control tick, and bare ``mj_step``. The balls drop onto the paddle and
    bounce on it and on the floor, so contacts and impact tracking are part of the cost."""
    import mujoco
    world = SimWorld(SceneOptions(n_balls=n_balls))
    q0 = np.array(world.robot.home_q)
    hold = world.data.qfrc_bias[:3].copy()
    kp, kd = np.array([300.0, 300.0, 60.0]), np.array([30.0, 30.0, 3.0])
    fixed, servo, raw = [], [], []
    for _ in range(repeats):
        world.reset()
        t0 = time.perf_counter()
        for _ in range(steps // 2):
            world.step(hold, 2)
        fixed.append(steps / (time.perf_counter() - t0))
        world.reset()
        t0 = time.perf_counter()
        for _ in range(steps // 2):
            js = world.joint_state()
            world.step(world.data.qfrc_bias[:3] + kp * (q0 - js.q) - kd * js.qd, 2)
        servo.append(steps / (time.perf_counter() - t0))
        world.reset()
        m, d = world.model, world.data
        d.ctrl[:3] = hold
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=steps)
        raw.append(steps / (time.perf_counter() - t0))
    return statistics.median(fixed), statistics.median(servo), statistics.median(raw)


def bench_render(n_balls: int = 2, pairs: int = 100, repeats: int = 5) -> float:
    """Median stereo pairs/s of ``StereoRenderer.render_pair`` (default noise, no drops)."""
    with StereoRenderer(SceneOptions(n_balls=n_balls), seed=0) as r:
        q = np.array(r.options.robot_description.home_q)
        rng = np.random.default_rng(0)
        balls = rng.uniform([-0.5, -0.5, 0.1], [0.5, 0.5, 1.0], size=(n_balls, 3))
        r.render_pair(q, balls)  # warm up (context, shaders)
        rates = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(pairs):
                r.render_pair(q, balls)
            rates.append(pairs / (time.perf_counter() - t0))
    return statistics.median(rates)


def bench_rigid_body(robot: str, calls: int) -> tuple[float, float]:
    """(median, mean) CPU seconds of one ``RigidBodyWorld.step(tau, 2)`` (see the module doc)."""
    import math

    from juggler_sim.rigid_body_world import RigidBodyWorld
    world = RigidBodyWorld(robot, 1)
    q0 = np.array(world.robot.home_q, float)
    hold = world.dynamics.gravity_torque(q0)
    inertia = np.diag(world.dynamics.mass_matrix(q0))
    drop = [0.05, 0.45, 1.2] if robot == 'buehgler' else [0.8, 0.0, 1.2]
    times = []
    for k in range(calls + 200):
        if k % 300 == 0:
            world.set_arm_state(q0)
            world.spawn_ball(0, drop)
        target = q0 + 0.2 * np.sin(2.0 * math.pi * 1.5 * k * 0.002 + np.arange(q0.size))
        tau = hold + inertia * (900.0 * (target - world.q) - 60.0 * world.qd)
        t0 = time.process_time()
        world.step(tau, 2)
        if k >= 200:   # warm-up left out
            times.append(time.process_time() - t0)
    return statistics.median(times), statistics.fmean(times)


def run(n_balls: int = 2, steps: int = 20000, pairs: int = 100, repeats: int = 5) -> BenchResult:
    """Both benchmarks."""
    sps, servo, raw = bench_physics(n_balls, steps, repeats)
    return BenchResult(sps, servo, raw, bench_render(n_balls, pairs, repeats))


def main(argv: list[str] | None = None) -> None:
    """Print physics steps/s and stereo render pairs/s (medians over repeats)."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--repeats', type=int, default=5)
    ap.add_argument('--steps', type=int, default=20000)
    ap.add_argument('--pairs', type=int, default=100)
    ap.add_argument('--balls', type=int, default=2)
    ap.add_argument('--rigid-body', type=int, default=0, metavar='N',
                    help='time the rigid_body world over N control periods instead')
    a = ap.parse_args(argv)
    if a.rigid_body:
        for robot in ('buehgler', 'wall_arm'):
            median, mean = bench_rigid_body(robot, a.rigid_body)
            print(f'rigid_body world {robot}: {median * 1e3:.3f} ms CPU median, '
                  f'{mean * 1e3:.3f} ms mean per 2 ms control period ({a.rigid_body} periods)')
        return
    res = run(a.balls, a.steps, a.pairs, a.repeats)
    for label, rate in (('SimWorld.step', res.steps_per_s),
                        ('SimWorld.step + Python PD servo', res.servo_steps_per_s),
                        ('bare mj_step', res.raw_steps_per_s)):
        print(f'physics: {rate:>10,.0f} steps/s  {1e6 / rate:5.1f} us/step  ({label})')
    print(f'render:  {res.pairs_per_s:,.1f} stereo pairs/s 640x480 mono8 '
          f'({1e3 / res.pairs_per_s:.2f} ms/pair)')
    print(f'(medians over {a.repeats} repeats, {a.balls} balls)')


if __name__ == '__main__':
    main()
