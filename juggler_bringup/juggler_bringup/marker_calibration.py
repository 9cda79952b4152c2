"""Camera registration from a calibration run: the striker's marker through a tour of poses.

``juggler calibrate cameras --simulate`` (juggler_bringup.calibrate): the arm carries the marker
of :mod:`juggler_description.calibration_marker` through poses chosen so that it faces both
cameras and lies inside both images (planned on the *nominal* rig, the only one the calibration
knows); the arm holds each pose while the cameras expose ``frames`` frames. What the calibration
then reads is what a real rig gives: the joint states (forward kinematics of the controller's
datasheet puts the marker in the world) and the two images (the marker's blob centroid), plus the
intrinsics of ``camera_info``. Per pose the frames are averaged (the camera's jitter), a pose whose
blob is missing, doubled or smaller than the disc the nominal rig predicts (partly hidden behind
the arm) is left out, and :func:`juggler_vision.camera_registration.register_stereo` solves each
camera by PnP and refines the pair jointly.

The simulated run: the MuJoCo arm of the simulator (any ``arm_parameters``, the perturbed rig's)
follows the tour under computed torque on the controller's model, exactly as
``calibrate arm --simulate`` runs its excitation, and the simulator's own renderer
(:class:`juggler_sim.stereo_rig.StereoRenderer`, with the rig's camera ``position``/``target``,
0.5 px jitter and the marker drawn) renders each exposure from the recorded joint state, as the
``stereo_camera`` node renders from ``sim/exposure/joint_states``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Array = np.ndarray


@dataclass(frozen=True)
class PoseTour:
    """Rest-to-rest quintic moves between ``poses`` (rad), each followed by a hold of ``hold`` s.

    ``sample(t)`` gives (q, qd, qdd) like an excitation, so the same drivers run it.
    """

    poses: Array
    move_times: Array
    hold: float

    @classmethod
    def through(cls, poses: Array, hold: float = 0.5, speed: float = 1.5,
                min_move: float = 0.4) -> PoseTour:
        """Moves timed so that no joint exceeds ``speed`` rad/s (a quintic's peak is 1.875
        distance / time)."""
        poses = np.asarray(poses, dtype=float)
        steps = np.abs(np.diff(poses, axis=0)).max(axis=1) if len(poses) > 1 else np.zeros(0)
        move = np.concatenate([[0.0], np.maximum(min_move, 1.875 * steps / speed)])
        return cls(poses, move, hold)

    @property
    def starts(self) -> Array:
        """Start time of each pose's hold (s)."""
        return np.cumsum(self.move_times) + self.hold * np.arange(len(self.poses))

    @property
    def duration(self) -> float:
        return float(self.starts[-1] + self.hold)

    @property
    def centre(self) -> Array:
        return self.poses[0]

    def sample(self, t: Array) -> tuple[Array, Array, Array]:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        q = np.empty((len(t), self.poses.shape[1]))
        qd, qdd = np.zeros_like(q), np.zeros_like(q)
        starts = self.starts
        for i, ti in enumerate(t):
            k = int(np.searchsorted(starts, ti, side='right'))   # moving towards pose k
            if k == 0 or k >= len(starts) or ti <= starts[k] - self.move_times[k]:
                q[i] = self.poses[max(0, min(k, len(starts)) - 1)]
                continue
            a, b, T = self.poses[k - 1], self.poses[k], self.move_times[k]
            s = (ti - (starts[k] - T)) / T
            d = b - a
            q[i] = a + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
            qd[i] = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
            qdd[i] = d * (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return q, qd, qdd


def plan_marker_poses(robot: str, count: int, seed: int = 0, margin_px: float = 40.0,
                      min_facing: float = 0.5, joint_margin: float = 0.2) -> Array:
    """``count`` joint poses (rad) where the marker faces both nominal cameras (cosine between the
    face normal and the direction to each optical centre >= ``min_facing``) and projects at least
    ``margin_px`` inside both nominal images; ordered to keep the moves short."""
    from juggler_control.arm_parameter_file import load_arm_model
    from juggler_description.calibration_marker import marker_normal, marker_position
    from juggler_sim.scene import get_robot
    from juggler_sim.stereo_geometry import StereoGeometry

    arm = load_arm_model(robot)
    geometry = StereoGeometry(get_robot(robot).stereo)
    cams = geometry.cameras
    low, high = arm.position_min + joint_margin, arm.position_max - joint_margin
    rng = np.random.default_rng(seed)
    chosen: list[Array] = []
    for _ in range(200 * count):
        q = rng.uniform(low, high)
        p, n = marker_position(robot, q), marker_normal(robot, q)
        ok = p[2] > -0.45    # well above the Buehgler's floor (z = -0.6) and the wall arm's
        for cam in cams:
            to_cam = cam.position - p
            ok = ok and float(n @ to_cam) >= min_facing * float(np.linalg.norm(to_cam))
            u, v = geometry.project(p[None], 'left' if cam is cams[0] else 'right')[0]
            ok = ok and margin_px <= u <= cam.width - margin_px and \
                margin_px <= v <= cam.height - margin_px
        if ok:
            chosen.append(q)
            if len(chosen) == count:
                break
    if len(chosen) < count:
        raise ValueError(f'found {len(chosen)} of {count} marker poses that both nominal cameras '
                         f'see; lower --poses or min_facing')
    order = [0]                           # nearest neighbour in joint space
    left = list(range(1, len(chosen)))
    while left:
        last = chosen[order[-1]]
        nxt = min(left, key=lambda i: float(np.abs(chosen[i] - last).max()))
        order.append(nxt)
        left.remove(nxt)
    return np.array([chosen[i] for i in order])


@dataclass(frozen=True)
class MarkerObservations:
    """Per kept pose: marker world position (FK, m), mean pixels in each image, frames used;
    the cameras' 3x4 P of camera_info; poses left out and why."""

    world: Array
    left: Array
    right: Array
    frames: Array
    p_left: Array
    p_right: Array
    left_out: dict[str, int]


def marker_observations(robot: str, tour: PoseTour, t: Array, q: Array, renderer,
                        frames: int = 10, camera_rate: float = 60.0,
                        min_area_fraction: float = 0.7) -> MarkerObservations:
    """Expose ``frames`` frames at ``camera_rate`` at the end of each hold of ``tour`` from the
    recorded joint states (t, q), find the marker in both images, average per pose."""
    from juggler_description.calibration_marker import MARKER_RADIUS, marker_position
    from juggler_vision.blob_detection import BlobConfig, detect_full_frame

    cams = renderer.geometry.cameras
    fx = float(cams[0].K[0, 0])
    blob_config = BlobConfig.from_geometry(focal_px=(fx, fx), distance_m=(1.0, 5.0),
                                           ball_radius_m=MARKER_RADIUS)
    rows: list[tuple[Array, Array, Array, int]] = []
    left_out = {'not seen in both images': 0, 'partly hidden': 0}
    ends = tour.starts + tour.hold
    nominal_cams = _nominal_geometry(robot).cameras
    for end in ends:
        stamps = end - (np.arange(frames)[::-1] + 0.5) / camera_rate
        uv: list[list[Array]] = [[], []]
        world = []
        hidden = False
        for stamp in stamps:
            k = int(np.clip(np.searchsorted(t, stamp), 0, len(t) - 1))
            frame = renderer.render_pair(q[k], None)
            p = marker_position(robot, q[k])
            found = [detect_full_frame(img, blob_config).blobs for img in (frame.left,
                                                                          frame.right)]
            if any(len(b) != 1 for b in found):
                continue
            for side, (blobs, cam) in enumerate(zip(found, nominal_cams)):
                depth = float(cam.R_world_optical[:, 2] @ (p - cam.position))
                disc = math.pi * (fx * MARKER_RADIUS / depth) ** 2
                hidden = hidden or blobs[0].area < min_area_fraction * disc
                uv[side].append(np.array([blobs[0].u, blobs[0].v]))
            world.append(p)
        if hidden:
            left_out['partly hidden'] += 1
        elif len(world) < max(1, frames // 2):
            left_out['not seen in both images'] += 1
        else:
            rows.append((np.mean(world, axis=0), np.mean(uv[0], axis=0), np.mean(uv[1], axis=0),
                         len(world)))
    if not rows:
        raise ValueError(f'the marker was not found in any pose ({left_out})')
    return MarkerObservations(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                              np.array([r[2] for r in rows]), np.array([r[3] for r in rows]),
                              cams[0].P.copy(), cams[1].P.copy(), left_out)


def _nominal_geometry(robot: str):
    from juggler_sim.scene import get_robot
    from juggler_sim.stereo_geometry import StereoGeometry
    return StereoGeometry(get_robot(robot).stereo)


def triangulation_rms(observations: MarkerObservations, camera_to_world: Array) -> float:
    """RMS distance (m) between the markers triangulated with pose ``camera_to_world`` (the left
    optical frame in the world) and where forward kinematics puts them."""
    import cv2

    inv = np.linalg.inv(camera_to_world)
    pl, pr = observations.p_left @ inv, observations.p_right @ inv
    x = cv2.triangulatePoints(pl, pr, observations.left.T.astype(float),
                              observations.right.T.astype(float))
    points = (x[:3] / x[3]).T
    return float(np.sqrt(np.mean(np.sum((points - observations.world) ** 2, axis=1))))


__all__ = ['MarkerObservations', 'PoseTour', 'marker_observations', 'plan_marker_poses',
           'triangulation_rms']
