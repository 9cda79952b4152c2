"""Wall juggling closed in MuJoCo without ROS: SimWorld + WallReference + TaskSpaceController
(benchmark).

The same cores as the node graph, with the same timing (docs/architecture.md, lockstep): physics at
1 kHz, control period h = 1 / control_rate; at tick t_k the controller computes the torque for
[t_k, t_k + h) from the joint state at t_k and the joint reference stamped t_k, which the law
computed one tick earlier from the ball estimate at t_{k-1} predicted by h (reference_delay). The
controller converts the joint reference back to a racket-pose reference and applies eq. (8) with PD
on the pose.

Ball estimate (no rendering here; control never reads ground truth directly): camera frames at
``camera_rate`` (exposed at the tick nearest n / camera_rate), usable only ``vision_delay`` after
exposure, so the estimate is stale by 10-20 ms through the impacts, as the real observer's is.

* ``observer='stereo'`` (default): the true ball centre projected through the wall rig's CameraInfo
P
  (juggler_sim WALL_ARM.stereo), ``pixel_sigma`` Gaussian noise per image coordinate (the rig's
  jitter), triangulated with covariance (juggler_vision.triangulation) and fed to the observer core
  (juggler_vision.ball_filter: Kalman filter with impact re-fits, plus a wall impact hypothesis
  along x), predicted to the time the law needs. Not modelled: occlusion, blob segmentation, frame
  drops.
* ``observer='noisy'``: each frame is the true state plus white noise (``noise_position``,
  ``noise_velocity``), predicted by the flight model (eqs. 5-6).

Counts come from the simulator's impact events (the ground truth the bags record as /sim/impacts),
scored as :mod:`juggler_bringup.scoring` defines racket hits, wall hits, runs and hit points.
Run ``python -m juggler_bringup.harness.wall_mujoco_loop --help``.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from juggler_bringup.scoring import (
    BALL_RADIUS,
    RUN_ENDERS,
    contact_centre,
    hit_point_errors,
    longest_wall_run,
    wall_hit_flags,
)
from juggler_control.impact_model import predict_ball
from juggler_control.racket_reference import JointReference, pose_reference
from juggler_control.task_space_control import TaskSpaceController, TaskSpaceGains
from juggler_control.wall_law import HitCommand, WallLaw, WallLawParams
from juggler_control.wall_reference import ReferenceConfig, WallReference
from juggler_description.wall_arm_kinematics import default_wall_arm
from juggler_interfaces.ballistics import apex_height

Array = np.ndarray


@dataclass(frozen=True)
class LoopConfig:
    """Timing, estimate noise (1 sigma, per camera frame) and where the ball starts."""

    duration: float = 30.0                 # s of sim time
    control_rate: float = 500.0            # Hz
    camera_rate: float = 120.0             # Hz
    vision_delay: float = 0.01  # s from exposure until a frame may be used
    observer: str = "stereo"  # 'stereo' (pixel noise + triangulation + BallFilter) or 'noisy'
    pixel_sigma: float = 0.5               # px per image coordinate ('stereo')
    noise_position: float = 0.002          # m ('noisy')
    noise_velocity: float = 0.03           # m/s ('noisy')
    ball_start: tuple[float, float, float] = (0.65, -0.25, 0.70)
    seed: int = 0
    stop_after_drop: bool = True


@dataclass
class Impact:
    """One ball impact from the simulator: time, category, ball centre at onset, ball velocities,
    the
    contact normal and the hit body's velocity there, and the law's command in force."""

    time: float
    body: str
    centre: Array
    v_before: Array
    v_after: Array
    normal: Array
    body_velocity: Array
    command: HitCommand | None = None


@dataclass
class LoopResult:
    """What happened: the impacts in order, the apexes after racket hits, and the cost."""

    params: WallLawParams
    impacts: list[Impact] = field(default_factory=list)
    sim_time: float = 0.0
    wall_time: float = 0.0
    ik_failures: int = 0

    def racket_hits(self) -> list[tuple[Impact, bool]]:
        """Racket impacts, each with whether the ball came off the wall since the previous one."""
        return [
            (self.impacts[k], wall) for k, wall in wall_hit_flags([ev.body for ev in self.impacts])
        ]

    def dropped(self) -> bool:
        """Whether the ball met the floor or the arm (a contact that ends a run)."""
        return any(ev.body in RUN_ENDERS for ev in self.impacts)

    def consecutive_wall_hits(self) -> int:
        """Longest run of wall hits (scoring.longest_wall_run)."""
        return longest_wall_run([ev.body for ev in self.impacts])

    def wall_hit_points(self, skip: int = 5) -> Array:
        """(n, 2) (x, y) of the ball centre at the racket hits that ended a wall flight, minus the
        first
        ``skip`` of them (the transient after the paddle phase)."""
        pts = [ev.centre[:2] for ev, after_wall in self.racket_hits() if after_wall]
        return np.array(pts[skip:]).reshape(-1, 2)

    def hit_point_errors(self, skip: int = 5) -> tuple[Array, Array]:
        """Mean and RMS of (x_b - x_bd, y_b - y_bd) at the wall-phase hits (m)."""
        mean, rms, _ = hit_point_errors(self.wall_hit_points(skip),
                                        [self.params.x_bd, self.params.y_bd])
        return mean, rms

    def apexes(self, skip: int = 5) -> Array:
        """Apex heights of the ball centre after the wall-phase racket hits (ballistic from
        v_after)."""
        hits = [ev for ev, after_wall in self.racket_hits() if after_wall][skip:]
        return np.array([apex_height(ev.centre[2], max(ev.v_after[2], 0.0), self.params.gravity)
                         for ev in hits])

    def summary(self) -> str:
        mean, rms = self.hit_point_errors()
        ap = self.apexes()
        target = 'off' if self.params.apex_height is None else f'{self.params.apex_height:.3f}'
        return (
            f"x_bd {self.params.x_bd:.3f}: {self.sim_time:.1f} s sim in {self.wall_time:.0f} s "
            f"wall, "
            f"{len(self.racket_hits())} racket hits, {self.consecutive_wall_hits()} consecutive "
            f"wall hits, "
            f"dropped {self.dropped()}; hit point error mean {np.round(mean * 100, 2)} cm, "
            f"RMS {np.round(rms * 100, 2)} cm; apex {np.mean(ap) if len(ap) else math.nan:.3f} "
            f"+- {np.std(ap) if len(ap) else math.nan:.3f} m (target {target}); IK failures "
            f"{self.ik_failures}"
        )


class NoisyFrames:
    """Camera frames of the ground truth plus noise, usable vision_delay after exposure (see module
    doc)."""

    def __init__(self, cfg: LoopConfig) -> None:
        self.cfg = cfg
        self.rng = np.random.default_rng(cfg.seed)
        self.frames: list[tuple[float, Array]] = []
        self.next_frame = 0

    def expose(self, t: float, p: Array, v: Array) -> None:
        if t + 1e-9 >= self.next_frame / self.cfg.camera_rate:
            self.next_frame += 1
            noise = np.concatenate([self.rng.normal(0.0, self.cfg.noise_position, 3),
                                    self.rng.normal(0.0, self.cfg.noise_velocity, 3)])
            self.frames.append((t, np.concatenate([p, v]) + noise))

    def estimate(self, t: float) -> Array | None:
        """The newest usable frame predicted to t by the flight model, or None before the first
        one."""
        usable = [f for f in self.frames if f[0] <= t - self.cfg.vision_delay + 1e-9]
        if not usable:
            return None
        self.frames = self.frames[len(usable) - 1:]
        t_e, w = usable[-1]
        return predict_ball(w, t - t_e)


class StereoFilterFrames:
    """Frames of the ball through the wall rig with pixel noise, triangulated, into BallFilter
    (module doc)."""

    def __init__(self, cfg: LoopConfig) -> None:
        from juggler_sim.scene import WALL_ARM
        from juggler_sim.stereo_geometry import StereoGeometry
        from juggler_vision.ball_filter import DEFAULT_IMPACTS, FilterConfig, ImpactHypothesis
        from juggler_vision.triangulation import StereoRig

        self.cfg = cfg
        self.rng = np.random.default_rng(cfg.seed)
        self.geometry = StereoGeometry(WALL_ARM.stereo)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = self.geometry.left.R_world_optical, self.geometry.left.position
        self.rig = StereoRig(self.geometry.left.P, self.geometry.right.P, pose)
        wall = ImpactHypothesis('wall', (1.0, 0.0, 0.0), 10.0, 0.02, 0.3)
        self.filter_config = FilterConfig(impact_hypotheses=DEFAULT_IMPACTS + (wall,))
        self.pending: list[tuple[float, Array, Array]] = []
        self.filter = None
        self.next_frame = 0

    def expose(self, t: float, p: Array, v: Array) -> None:
        if t + 1e-9 < self.next_frame / self.cfg.camera_rate:
            return
        self.next_frame += 1
        uv = [self.geometry.project(p[None], cam)[0] + self.rng.normal(0.0, self.cfg.pixel_sigma, 2)
              for cam in ('left', 'right')]
        point = self.rig.triangulate(uv[0], uv[1], self.cfg.pixel_sigma)
        self.pending.append((t, point.position, point.covariance))

    def estimate(self, t: float) -> Array | None:
        from juggler_vision.ball_filter import BallFilter

        while self.pending and self.pending[0][0] <= t - self.cfg.vision_delay + 1e-9:
            t_e, z, r = self.pending.pop(0)
            if self.filter is None:
                self.filter = BallFilter(t_e, z, r, self.filter_config)
            else:
                self.filter.update(t_e, z, r)
        if self.filter is None or self.filter.n_updates < 3:
            return None
        return self.filter.predict(t)[0]


def run(
    params: WallLawParams | None = None,
    cfg: LoopConfig | None = None,
    reference: ReferenceConfig | None = None,
    gains: TaskSpaceGains | None = None,
) -> LoopResult:
    """Simulate wall juggling from a ball released above the racket (sec. 5) for cfg.duration."""
    from juggler_sim.scene import SceneOptions  # the simulator is only needed here
    from juggler_sim.world import SimWorld

    params = WallLawParams(ball_radius=BALL_RADIUS) if params is None else params
    cfg = LoopConfig() if cfg is None else cfg
    arm = default_wall_arm()
    world = SimWorld(
        SceneOptions(robot="wall_arm", n_balls=1, alpha=params.e, wall_restitution=params.e_w),
        spawn_balls=False,
    )
    world.spawn_ball(0, cfg.ball_start)
    law = WallReference(WallLaw(params), arm, reference)
    controller = TaskSpaceController(arm, gains)
    if cfg.observer not in ('stereo', 'noisy'):
        raise ValueError(f"observer must be 'stereo' or 'noisy', got {cfg.observer!r}")
    frames = StereoFilterFrames(cfg) if cfg.observer == 'stereo' else NoisyFrames(cfg)
    h = 1.0 / cfg.control_rate
    steps = int(round(h / world.timestep))
    result = LoopResult(params)
    js = world.joint_state()
    ref = JointReference(js.q.copy(), np.zeros(5), np.zeros(5))   # hold until the first law output
    start = time.perf_counter()
    for k in range(int(round(cfg.duration * cfg.control_rate))):
        t = k * h
        js = world.joint_state()
        truth = world.ball_states()
        frames.expose(t, truth.positions[0], truth.velocities[0])
        # the law, one tick ahead: the reference for t + h from the estimate at t predicted by h
        w = frames.estimate(t + h)
        try:
            next_ref, _ = law.joint(
                t + h, None if w is None else w[:3], None if w is None else w[3:]
            )
        except ValueError:
            result.ik_failures += 1
            next_ref = JointReference(ref.q, np.zeros(5), np.zeros(5))
        tau = controller.torque(js.q, js.qd, *_pose_args(ref, arm))
        for ev in world.step(tau, steps):
            n = ev.normal
            result.impacts.append(
                Impact(
                    ev.time,
                    ev.body,
                    contact_centre(ev.point, n),
                    ev.ball_velocity_before,
                    ev.ball_velocity_after,
                    n,
                    ev.body_velocity,
                    law.command,
                )
            )
        ref = next_ref
        if cfg.stop_after_drop and result.dropped():
            break
    result.sim_time = world.time
    result.wall_time = time.perf_counter() - start
    return result


def _pose_args(ref: JointReference, arm) -> tuple[Array, Array, Array]:
    pose = pose_reference(ref, arm)
    return pose.x, pose.xd, pose.xdd


def sweep(values: Array, params: WallLawParams, cfg: LoopConfig) -> list[LoopResult]:
    """One run per target x_bd (the eq. (24) sweep)."""
    return [run(replace(params, x_bd=float(x)), cfg) for x in values]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--duration', type=float, default=LoopConfig.duration, help='sim seconds')
    ap.add_argument('--x-bd', type=float, default=0.65)
    ap.add_argument('--y-bd', type=float, default=-0.25)
    ap.add_argument(
        "--apex", type=float, default=0.80, help="height-loop apex (m); <= 0: paper k_h"
    )
    ap.add_argument('--observer', choices=('stereo', 'noisy'), default=LoopConfig.observer)
    ap.add_argument('--pixel-sigma', type=float, default=LoopConfig.pixel_sigma)
    ap.add_argument('--noise-position', type=float, default=LoopConfig.noise_position)
    ap.add_argument('--noise-velocity', type=float, default=LoopConfig.noise_velocity)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument(
        "--sweep", type=float, nargs="*", help="x_bd values to sweep instead of one run"
    )
    ap.add_argument('--plot', help='sweep plot file (png)')
    a = ap.parse_args(argv)
    params = WallLawParams(x_bd=a.x_bd, y_bd=a.y_bd, ball_radius=BALL_RADIUS,
                           apex_height=a.apex if a.apex > 0 else None)
    cfg = LoopConfig(duration=a.duration, observer=a.observer, pixel_sigma=a.pixel_sigma,
                     noise_position=a.noise_position, noise_velocity=a.noise_velocity, seed=a.seed)
    if not a.sweep:
        print(run(params, cfg).summary())
        return
    results = sweep(np.array(a.sweep), params, cfg)
    for r in results:
        print(r.summary())
    if a.plot:
        from juggler_bringup.harness.wall_sweep_plot import plot_sweep
        plot_sweep(results, a.plot)


if __name__ == '__main__':
    main()
