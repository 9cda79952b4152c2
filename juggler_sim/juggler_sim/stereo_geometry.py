"""Geometry of the simulated stereo camera pair: intrinsics, poses, projection, CameraInfo.

No ROS and no MuJoCo import: the camera models that a calibration or a test needs without a
renderer. Rendering is :mod:`juggler_sim.stereo_rig`.

Geometry
--------
Two pinhole cameras with the same orientation (a rectified pair, no distortion), the right one
``baseline`` metres along the left one's x axis. Optical frames follow ROS: z forward, x right,
y down. Pixel coordinates follow ROS/OpenCV: the centre of pixel (col, row) is at (col, row), so
an image of width W has its optical centre at ``cx = (W - 1) / 2``. CameraInfo:

* ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``, ``D = 0`` (plumb_bob), ``R = I``;
* ``P_left = [K | 0]``, ``P_right = [K | (-fx * baseline, 0, 0)]``: both project points
  expressed in the **left** optical frame (``stereo_left_optical``), as ROS stereo does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class CameraNoise:
    """Camera noise model (applied by juggler_sim.stereo_rig, see there). Defaults: 0.5 px
    jitter."""

    pixel_sigma: float = 0.5
    intensity_sigma: float = 0.0
    drop_probability: float = 0.0


#: noise switched off (geometry tests, ground-truth renders)
NO_NOISE = CameraNoise(pixel_sigma=0.0, intensity_sigma=0.0, drop_probability=0.0)


@dataclass(frozen=True)
class StereoConfig:
    """Stereo rig: resolution, focal length, baseline, pose, noise.

    The defaults see the Buehgler juggling volume (cylinder of radius 0.66 m about the z axis,
    z from dg - 0.1 to dg + 1.0 m) whole in both cameras with >= 20 px margin: the rig stands
    3 m from (0, 0, 0.5) at 20 deg elevation on the +x side, looking at it.

    Attributes:
        width, height: image size (px).
        fx: focal length in pixels (square pixels: fy = fx).
        baseline: distance between the optical centres along the left camera's x axis (m).
        position: midpoint of the two optical centres (m, world).
        target: point the optical axes are parallel to the direction to (m, world).
        up: world direction that appears up in the image (the image y axis points against it).
        name: camera prefix: cameras ``{name}_left``/``{name}_right``, optical frames
            ``{name}_left_optical``/``{name}_right_optical``.
        noise: noise model.
        off_axis: shift the principal points (``cx`` of the left camera down, of the right one
            up, by ``fx * baseline / 2 / distance to target``) so the target is at the centre of
            both images, as in the rectified pair of a toed-in rig; it keeps the volume in view
            with a baseline wide enough for millimetre depth. Rows stay identical (rectified).
    """

    width: int = 640
    height: int = 480
    fx: float = 700.0
    baseline: float = 0.8
    position: tuple[float, float, float] = (2.819, 0.0, 1.526)
    target: tuple[float, float, float] = (0.0, 0.0, 0.5)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    name: str = 'stereo'
    noise: CameraNoise = field(default_factory=CameraNoise)
    off_axis: bool = False


@dataclass(frozen=True)
class CameraModel:
    """One rectified pinhole camera of the pair, with its ROS CameraInfo matrices.

    Attributes:
        name: MuJoCo camera name (``stereo_left``).
        frame_id: ROS optical frame (``stereo_left_optical``).
        width, height: image size (px).
        K: 3x3 intrinsics. P: 3x4 projection of points in the *left* optical frame.
        position: optical centre (m, world).
        R_world_optical: 3x3 rotation whose columns are the optical x, y, z axes in world.
    """

    name: str
    frame_id: str
    width: int
    height: int
    K: np.ndarray
    P: np.ndarray
    position: np.ndarray
    R_world_optical: np.ndarray

    def camera_info(self) -> dict:
        """CameraInfo fields (flattened row-major, as in ``sensor_msgs/CameraInfo``)."""
        return {
            'frame_id': self.frame_id,
            'width': self.width,
            'height': self.height,
            'distortion_model': 'plumb_bob',
            'd': [0.0] * 5,
            'k': self.K.reshape(-1).tolist(),
            'r': np.eye(3).reshape(-1).tolist(),
            'p': self.P.reshape(-1).tolist(),
        }

    def quaternion_xyzw(self) -> np.ndarray:
        """Orientation of the optical frame in world as a unit quaternion (x, y, z, w)."""
        return rotation_to_quaternion_xyzw(self.R_world_optical)


class StereoGeometry:
    """Poses, CameraInfo and projections of a :class:`StereoConfig`."""

    def __init__(self, config: StereoConfig = StereoConfig()):
        self.config = config
        c = np.asarray(config.position, float)
        R = look_at_rotation(c, np.asarray(config.target, float), np.asarray(config.up, float))
        fx = float(config.fx)
        cx = (config.width - 1) / 2.0
        cy = (config.height - 1) / 2.0
        # Off-axis (shifted principal point) so the target is at the centre of both images: the
        # rectified image pair of a toed-in rig. It lets a wide baseline -- depth precision goes
        # as 1 / baseline -- keep the whole volume in both views.
        shift = fx * 0.5 * config.baseline / float(np.linalg.norm(
            np.asarray(config.target, float) - c)) if config.off_axis else 0.0
        K_left = np.array([[fx, 0.0, cx - shift], [0.0, fx, cy], [0.0, 0.0, 1.0]])
        K_right = np.array([[fx, 0.0, cx + shift], [0.0, fx, cy], [0.0, 0.0, 1.0]])
        half = 0.5 * config.baseline * R[:, 0]
        P_left = np.hstack([K_left, np.zeros((3, 1))])
        P_right = np.hstack([K_right, np.zeros((3, 1))])
        P_right[0, 3] = -fx * config.baseline
        self.left = CameraModel(f'{config.name}_left', f'{config.name}_left_optical',
                                config.width, config.height, K_left, P_left, c - half, R)
        self.right = CameraModel(f'{config.name}_right', f'{config.name}_right_optical',
                                 config.width, config.height, K_right, P_right, c + half, R.copy())

    @property
    def cameras(self) -> tuple[CameraModel, CameraModel]:
        return (self.left, self.right)

    def to_left_optical(self, points_world: np.ndarray) -> np.ndarray:
        """World points (N, 3) -> coordinates in the left optical frame (N, 3)."""
        p = np.atleast_2d(np.asarray(points_world, float))
        return (p - self.left.position) @ self.left.R_world_optical

    def project(self, points_world: np.ndarray, camera: str = 'left') -> np.ndarray:
        """Pixel coordinates (N, 2) of world points through CameraInfo ``P`` of ``camera``."""
        cam = self.left if camera == 'left' else self.right
        X = self.to_left_optical(points_world)
        uvw = X @ cam.P[:, :3].T + cam.P[:, 3]
        return uvw[:, :2] / uvw[:, 2:3]


def rotation_to_quaternion_xyzw(r: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w), w >= 0, of rotation matrix r (Shepperd's method)."""
    r = np.asarray(r, dtype=float)
    trace = float(np.trace(r))
    if trace > 0.0:
        k = 2.0 * math.sqrt(1.0 + trace)
        q = [(r[2, 1] - r[1, 2]) / k, (r[0, 2] - r[2, 0]) / k, (r[1, 0] - r[0, 1]) / k, 0.25 * k]
    else:
        i = int(np.argmax(np.diag(r)))
        j, m = (i + 1) % 3, (i + 2) % 3
        k = 2.0 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[m, m])
        q = [0.0, 0.0, 0.0, (r[m, j] - r[j, m]) / k]
        q[i], q[j], q[m] = 0.25 * k, (r[j, i] + r[i, j]) / k, (r[m, i] + r[i, m]) / k
    q = np.array(q)
    return q if q[3] >= 0.0 else -q


def look_at_rotation(position: np.ndarray, target: np.ndarray,
                     up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """Rotation (columns = optical x, y, z in world) of a camera at ``position`` facing
    ``target``."""
    z = target - position
    z = z / np.linalg.norm(z)
    x = np.cross(z, up)
    nx = np.linalg.norm(x)
    if nx < 1e-9:
        raise ValueError('camera looks along its up vector')
    x = x / nx
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def fits_in_view(geometry: StereoGeometry, points_world: np.ndarray, margin_px: float = 0.0
                 ) -> bool:
    """True if every point projects into both images with ``margin_px`` to spare (and in front)."""
    X = geometry.to_left_optical(points_world)
    if np.any(X[:, 2] <= 0):
        return False
    w, h = geometry.config.width, geometry.config.height
    for cam in ('left', 'right'):
        uv = geometry.project(points_world, cam)
        if (np.any(uv[:, 0] < margin_px) or np.any(uv[:, 0] > w - 1 - margin_px)
                or np.any(uv[:, 1] < margin_px) or np.any(uv[:, 1] > h - 1 - margin_px)):
            return False
    return True


def cylinder_points(radius: float, z_min: float, z_max: float, n: int = 72) -> np.ndarray:
    """Points on the rims of a z-axis cylinder (for view checks of the juggling volume)."""
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    rim = np.column_stack([radius * np.cos(t), radius * np.sin(t)])
    return np.vstack([np.column_stack([rim, np.full(n, z)]) for z in (z_min, z_max)])


__all__ = [
    'CameraModel', 'CameraNoise', 'NO_NOISE', 'StereoConfig', 'StereoGeometry', 'cylinder_points',
    'fits_in_view', 'look_at_rotation', 'rotation_to_quaternion_xyzw',
]
