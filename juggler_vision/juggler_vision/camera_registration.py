"""Camera registration: the stereo pair's pose in the arm's base frame from a marker. No ROS
imports.

A bright marker rigid on the striker is carried through a set of arm poses; forward kinematics gives
its world position X_k at each, and each camera sees it at pixel u_k. The unknown is the
``camera_pose`` the stereo processor uses: T_wL, the left optical frame in the world (the right
camera is fixed to it by its CameraInfo P, a rectified pair: P_right = K_right [I | -b e_x], whose
principal point may differ from the left one's, as in the simulated off-axis pair).

1. Per camera, PnP (``cv2.solvePnP``, iterative, on the intrinsics K from camera_info and no
   distortion, as published) gives the world -> camera pose independently; the right camera's pose
   implies a left pose T_wR . Trans(-b, 0, 0). The two agree when the data and the rig model do.
2. Joint refinement: Gauss-Newton on the 6 pose parameters of T_wL (a rotation-vector increment and
   a translation), minimising the reprojection error of every marker in both images through P_left
   and P_right, started from the left camera's PnP.

Why a marker and forward kinematics rather than the juggle: an impact tells only that the ball
touched the striker's plane somewhere, one constraint per impact, whereas a marker gives two per
image and its position on the striker is designed, so a few dozen poses fix the 6 pose parameters
to far below a millimetre. The arm's kinematics are the better-known part of the rig (machined
lengths, encoder angles), which makes the arm the reference the cameras are registered to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

Array = np.ndarray


@dataclass(frozen=True)
class Registration:
    """T_wL (4x4), per-image RMS reprojection error (px), and the per-camera PnP left poses."""

    camera_to_world: Array
    rms_px: float
    pnp_left: Array
    pnp_right_as_left: Array
    points: int


def _rotvec(r: Array) -> Array:
    return cv2.Rodrigues(np.asarray(r, dtype=float))[0].ravel()


def _rotation(v: Array) -> Array:
    return cv2.Rodrigues(np.asarray(v, dtype=float).reshape(3, 1))[0]


def _check_inputs(world: Array, uv: Array, name: str) -> None:
    if world.ndim != 2 or world.shape[1] != 3:
        raise ValueError(f'marker positions must be (N, 3) metres, got shape {world.shape}')
    if uv.shape != (world.shape[0], 2):
        raise ValueError(
            f"{name} pixels must be (N, 2) matching {world.shape[0]} markers, got {uv.shape}"
        )
    if world.shape[0] < 6:
        raise ValueError(f'need at least 6 marker poses to register a camera, got {world.shape[0]}')
    spread = np.linalg.svd(world - world.mean(axis=0), compute_uv=False)
    if spread[1] < 0.05 * math.sqrt(world.shape[0]):
        raise ValueError(
            f"the marker positions are (nearly) on a line (spread {spread} m): move the arm "
            f"through poses that span a volume of at least 0.2 m per axis"
        )


def pnp_camera_pose(world: Array, uv: Array, k: Array) -> Array:
    """Camera (optical frame) -> world 4x4 from PnP with intrinsics K and no distortion."""
    ok, rvec, tvec = cv2.solvePnP(
        world.astype(np.float64),
        uv.astype(np.float64),
        np.asarray(k, float),
        None,
        flags=cv2.SOLVEPNP_ITERATIVE,
    )
    if not ok:
        raise ValueError('solvePnP found no pose: check that pixels and markers correspond')
    r = _rotation(rvec)
    t = np.eye(4)
    t[:3, :3] = r.T
    t[:3, 3] = -r.T @ tvec.ravel()
    return t


def _project(p: Array, world_to_left: Array, x: Array) -> Array:
    h = (p @ world_to_left) @ np.hstack([x, np.ones((len(x), 1))]).T
    return (h[:2] / h[2]).T


def _residual(
    pose6: Array, p_left: Array, p_right: Array, world: Array, uv_l: Array, uv_r: Array
) -> Array:
    t = np.eye(4)
    t[:3, :3] = _rotation(pose6[:3])
    t[:3, 3] = pose6[3:]
    inv = np.linalg.inv(t)
    return np.concatenate([(_project(p_left, inv, world) - uv_l).ravel(),
                           (_project(p_right, inv, world) - uv_r).ravel()])


def register_stereo(world: Array, uv_left: Array, uv_right: Array, p_left: Array, p_right: Array,
                    iterations: int = 20) -> Registration:
    """The left optical frame's pose T_wL from marker positions (N, 3) and both cameras' pixels."""
    world, uv_left, uv_right = (np.asarray(a, dtype=float) for a in (world, uv_left, uv_right))
    _check_inputs(world, uv_left, 'left')
    _check_inputs(world, uv_right, 'right')
    p_left, p_right = (
        np.asarray(p_left, float).reshape(3, 4),
        np.asarray(p_right, float).reshape(3, 4),
    )
    k_left, k_right = p_left[:, :3], p_right[:, :3]
    if not np.allclose(p_left[:, 3], 0.0):
        raise ValueError(
            "expected the left camera's P = K_left [I | 0] and the right one's P = K_right [I | t] "
            "(ROS stereo: both in the left optical frame)"
        )
    # right camera coordinates = left + offset; the principal points may differ (off-axis pair)
    offset = np.linalg.solve(k_right, p_right[:, 3])
    left = pnp_camera_pose(world, uv_left, k_left)
    right = pnp_camera_pose(world, uv_right, k_right)
    shift = np.eye(4)
    shift[:3, 3] = offset                     # left optical frame expressed in the right one
    right_as_left = right @ shift
    x = np.concatenate([_rotvec(left[:3, :3]), left[:3, 3]])
    f = _residual(x, p_left, p_right, world, uv_left, uv_right)
    for _ in range(iterations):
        h = 1e-7
        jac = np.column_stack(
            [
                (_residual(x + h * e, p_left, p_right, world, uv_left, uv_right) - f) / h
                for e in np.eye(6)
            ]
        )
        step = np.linalg.lstsq(jac, -f, rcond=None)[0]
        x_new = x + step
        f_new = _residual(x_new, p_left, p_right, world, uv_left, uv_right)
        if f_new @ f_new >= f @ f:
            break
        x, f = x_new, f_new
        if np.max(np.abs(step)) < 1e-12:
            break
    t = np.eye(4)
    t[:3, :3] = _rotation(x[:3])
    t[:3, 3] = x[3:]
    return Registration(t, float(np.sqrt(np.mean(f ** 2))), left, right_as_left, len(world))


def pose_difference(a: Array, b: Array) -> tuple[float, float]:
    """(translation distance m, rotation angle deg) between two 4x4 poses."""
    dr = a[:3, :3].T @ b[:3, :3]
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (float(np.trace(dr)) - 1.0) / 2.0))))
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), angle


def pose_vector(t: Array) -> list[float]:
    """[x, y, z, qx, qy, qz, qw] (the processor's ``camera_pose``) of a 4x4 pose."""
    r = t[:3, :3]
    qw = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    qx = math.copysign(
        math.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0, r[2, 1] - r[1, 2]
    )
    qy = math.copysign(
        math.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0, r[0, 2] - r[2, 0]
    )
    qz = math.copysign(
        math.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0, r[1, 0] - r[0, 1]
    )
    return [float(v) for v in (*t[:3, 3], qx, qy, qz, qw)]


__all__ = ['Registration', 'pnp_camera_pose', 'pose_difference', 'pose_vector', 'register_stereo']
