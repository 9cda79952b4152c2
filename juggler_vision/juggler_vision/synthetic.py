"""Synthetic data with known answers, for the tests and the benchmark (no MuJoCo).

* `make_rig`: a rectified stereo pair looking horizontally at the juggling volume.
* `render_discs`: white discs at sub-pixel positions on black, antialiased by supersampling.
* `bouncing_ball`: eq. (1) flight with eq. (3) impacts on a horizontal paddle plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from juggler_interfaces.ballistics import fall_time, predict_ball

from .triangulation import StereoRig

BALL_RADIUS = 0.02


def make_rig(
    fx: float = 600.0,
    baseline: float = 0.4,
    distance: float = 2.0,
    height: float = 0.5,
    size: tuple[int, int] = (640, 480),
) -> tuple[StereoRig, np.ndarray, np.ndarray, np.ndarray]:
    """Rig whose left camera sits at (-baseline/2, -distance, height), looking along world +y.

    Optical frame: z forward = world +y, x right = world +x, y down = world -z. Returns the rig
    (world frame in and out) and the CameraInfo P_left, P_right and camera_to_world pose.
    """
    w, h = size
    k = np.array([[fx, 0.0, (w - 1) / 2.0], [0.0, fx, (h - 1) / 2.0], [0.0, 0.0, 1.0]])
    p_left = np.hstack([k, np.zeros((3, 1))])
    p_right = p_left.copy()
    p_right[0, 3] = -fx * baseline
    pose = np.eye(4)
    pose[:3, :3] = np.array(
        [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
    )  # columns: x_c, y_c, z_c
    pose[:3, 3] = [-baseline / 2.0, -distance, height]
    return StereoRig(p_left, p_right, pose), p_left, p_right, pose


def render_discs(
    centers_uv: list[tuple[float, float]],
    radii_px: list[float],
    shape: tuple[int, int] = (480, 640),
    supersample: int = 4,
    level: int = 255,
    lens=None,
) -> np.ndarray:
    """mono8 image of filled discs; each pixel's grey level is its covered fraction x level.

    lens: a lens_distortion.LensModel: then the discs are given in *rectified* pixels and the
    image is the raw (distorted) one: each raw sub-pixel is mapped to the rectified image
    (lens.rectified_pixels) and lit when it falls in a disc there, the exact image a distorting
    lens makes of the rectified scene.
    """
    img = np.zeros(shape, dtype=np.float32)
    n = supersample
    offs = (np.arange(n) + 0.5) / n - 0.5  # sub-sample offsets around each pixel centre
    for (u, v), r in zip(centers_uv, radii_px):
        cu, cv, reach = u, v, r + 1.0
        if lens is not None:
            raw = lens.raw_pixel((u, v))
            if raw is None:
                continue
            cu, cv, reach = raw[0], raw[1], 2.0 * r + 4.0  # the lens scales a disc by < 2
        x0, x1 = max(0, int(np.floor(cu - reach))), min(shape[1], int(np.ceil(cu + reach + 1)))
        y0, y1 = max(0, int(np.floor(cv - reach))), min(shape[0], int(np.ceil(cv + reach + 1)))
        if x1 <= x0 or y1 <= y0:
            continue
        xs = (np.arange(x0, x1)[:, None] + offs[None, :]).ravel()
        ys = (np.arange(y0, y1)[:, None] + offs[None, :]).ravel()
        if lens is None:
            inside = ((xs[None, :] - u) ** 2 + (ys[:, None] - v) ** 2) <= r * r
        else:
            gx, gy = np.meshgrid(xs, ys)
            rect = lens.rectified_pixels(np.stack([gx.ravel(), gy.ravel()], axis=1))
            inside = ((rect[:, 0] - u) ** 2 + (rect[:, 1] - v) ** 2 <= r * r).reshape(gy.shape)
        cover = inside.reshape(y1 - y0, n, x1 - x0, n).mean(axis=(1, 3))
        img[y0:y1, x0:x1] = np.maximum(img[y0:y1, x0:x1], cover * level)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def render_stereo(rig: StereoRig, positions: list[np.ndarray], radius: float = BALL_RADIUS):
    """Left and right images of balls at world positions (blob radius f R / Z)."""
    out = []
    for pmat in (rig.p_left, rig.p_right):
        uvs, radii = [], []
        for x in positions:
            h = pmat[:, :3] @ x + pmat[:, 3]
            uvs.append((h[0] / h[2], h[1] / h[2]))
            radii.append(rig.fx * radius / h[2])
        out.append(render_discs(uvs, radii))
    return out[0], out[1]


@dataclass
class Trajectory:
    t: np.ndarray  # (n,)
    position: np.ndarray  # (n, 3)
    velocity: np.ndarray  # (n, 3)
    impact_times: list[float]


def bouncing_ball(
    p0: np.ndarray,
    v0: np.ndarray,
    times: np.ndarray,
    paddle_z: float = 0.3,
    alpha: float = 0.8,
    paddle_speed: float | None = None,
) -> Trajectory:
    """Ball on eq. (1) above a horizontal paddle plane z = paddle_z, bouncing by eq. (3).

    Eq. (3) with n = z: only v_z changes, v_z' = v_z + (1 + alpha)(v_paddle - v_z). The paddle
    speed defaults to the one that returns the ball to the same apex (v_z' = -v_z), so the
    juggle is periodic.
    """
    w = np.concatenate([np.asarray(p0, dtype=float), np.asarray(v0, dtype=float)])
    t = float(times[0])
    states, impacts = [], []
    for t_out in times:
        while True:
            # Time until the ball centre falls to the paddle plane.
            t_hit = fall_time(w[2], w[5], paddle_z)
            if t_hit is None:
                raise ValueError(f'bouncing_ball: the flight from z = {w[2]:.3f} m never reaches '
                                 f'the paddle plane z = {paddle_z} m; start it above the plane')
            if t + t_hit > t_out:
                break
            w = predict_ball(w, t_hit)
            vz = w[5]
            vp = vz * (1.0 - 2.0 / (1.0 + alpha)) if paddle_speed is None else paddle_speed
            w[5] = vz + (1.0 + alpha) * (vp - vz)  # eq. (3), n = e_z
            t += t_hit
            impacts.append(t)
        states.append(predict_ball(w, t_out - t))
    out = np.array(states).reshape(-1, 6)
    return Trajectory(np.asarray(times, dtype=float), out[:, :3], out[:, 3:], impacts)


def noisy_measurements(
    rig: StereoRig, positions: np.ndarray, sigma_px: float, rng: np.random.Generator
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Project, add pixel noise, triangulate: (position, covariance) per sample."""
    out = []
    for x in positions:
        uvl, uvr = rig.project(x)
        uvl = uvl + rng.normal(0.0, sigma_px, 2)
        uvr = uvr + rng.normal(0.0, sigma_px, 2)
        sp = rig.triangulate(uvl, uvr, sigma_px)
        out.append((sp.position, sp.covariance))
    return out

