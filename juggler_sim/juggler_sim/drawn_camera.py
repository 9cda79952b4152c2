"""Camera images drawn with OpenCV from the projected ball, as a real camera pair delivers them.

Where ``stereo_rig.StereoRenderer`` renders the MuJoCo scene through ideal pinhole cameras
(mono8, identical stamps, no distortion), this draws what a pair of real cameras sends: the ball
through a lens with ``plumb_bob`` distortion (``cv2.projectPoints`` of the ball centre, a disc of
the projected radius drawn antialiased with sub-pixel precision), as an orange ping-pong ball on
a dark background, delivered as the raw ``bayer_rggb8`` mosaic, and the right camera exposing
``right_offset`` seconds after the left (free-running cameras). Only balls are drawn: no arm,
so nothing hides the ball (a simplification against the MuJoCo render).

The rectified geometry (K, P, poses) is the simulator's ``StereoGeometry``; the lens maps the
camera frame to raw pixels with the same K and distortion D, R = I (raw and rectified frames
coincide, the image is only distorted). No ROS import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from juggler_sim.stereo_geometry import CameraModel, StereoGeometry

#: a moderate wide-angle lens: ~8 px at the corners of a 640x480 image at fx 700
DEFAULT_DISTORTION = (-0.12, 0.05, 0.0005, -0.0004, 0.0)
BALL_RGB = (255, 140, 0)  # orange: grey 151 after BT.601, above the processor's threshold 128
SHIFT = 4  # cv2 drawing with 4 fractional bits: 1/16 px positions and radii
BACKGROUND = 8  # the dark background's grey level, in every channel
PATCH_PAD = 4  # px beyond a disc's radius: its antialiased edge reaches ~1 px past it


def mosaic_rggb(rgb: np.ndarray) -> np.ndarray:
    """The raw image an RGGB sensor takes of ``rgb``: each pixel keeps its filter's colour."""
    out = np.empty(rgb.shape[:2], np.uint8)
    out[0::2, 0::2] = rgb[0::2, 0::2, 0]
    out[0::2, 1::2] = rgb[0::2, 1::2, 1]
    out[1::2, 0::2] = rgb[1::2, 0::2, 1]
    out[1::2, 1::2] = rgb[1::2, 1::2, 2]
    return out


@dataclass
class DrawnCamera:
    model: CameraModel
    baseline_offset: float  # m along the optical x axis from the left camera (0 or B)
    distortion: np.ndarray

    def camera_info(self) -> dict:
        info = self.model.camera_info()
        info['d'] = [float(d) for d in self.distortion]
        return info

    def raw_pixels(self, points_left_optical: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Raw (distorted) pixels (N, 2) and depths (N,) of points in the left optical frame."""
        x = np.atleast_2d(points_left_optical) - np.array([self.baseline_offset, 0.0, 0.0])
        uv, _ = cv2.projectPoints(x.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.model.K,
                                  self.distortion)
        return uv.reshape(-1, 2), x[:, 2]


class DrawnStereo:
    """Draws both cameras' raw Bayer images of balls at given world positions."""

    def __init__(self, geometry: StereoGeometry, distortion=DEFAULT_DISTORTION,
                 ball_radius: float = 0.02, pixel_sigma: float = 0.0, seed: int = 0) -> None:
        d = np.asarray(distortion, float)
        if d.shape != (5,) or not np.all(np.isfinite(d)):
            raise ValueError(f'distortion must be 5 finite plumb_bob coefficients, got {d}')
        self.geometry = geometry
        baseline = -geometry.right.P[0, 3] / geometry.right.P[0, 0]
        self.cameras = (
            DrawnCamera(geometry.left, 0.0, d),
            DrawnCamera(geometry.right, baseline, d),
        )
        self.radius, self.pixel_sigma = ball_radius, pixel_sigma
        self.rng = np.random.default_rng(seed)

    def draw(self, index: int, positions_world: np.ndarray) -> np.ndarray:
        """(H, W) bayer_rggb8 image of camera ``index`` (0 left, 1 right) seeing the balls."""
        model = self.cameras[index].model
        return paint(self.discs(index, positions_world), model.height, model.width)

    def discs(self, index: int, positions_world: np.ndarray) -> list[Disc]:
        """The discs camera ``index`` sees of balls at ``positions_world`` (with its jitter)."""
        cam = self.cameras[index]
        pts = np.atleast_2d(np.asarray(positions_world, float))
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if not len(pts):
            return []
        optical = self.geometry.to_left_optical(pts)
        uv, depth = cam.raw_pixels(optical)
        uv = uv + self.rng.normal(0.0, self.pixel_sigma, uv.shape) if self.pixel_sigma else uv
        out = []
        for (u, v), z, x in zip(uv, depth, optical):
            if z <= 0:
                continue
            r = cam.model.K[0, 0] * self.radius / z
            # Only a ball whose pinhole image meets the frame: the lens polynomial folds
            # far-off points back into the image, and cv2 refuses centres beyond int range
            # (a ball flown far away killed the driver in real time)
            pin = cam.model.K @ ((x - np.array([cam.baseline_offset, 0.0, 0.0])) / z)
            margin = r + 0.25 * cam.model.width
            if not (-margin <= pin[0] <= cam.model.width + margin
                    and -margin <= pin[1] <= cam.model.height + margin):
                continue
            out.append(Disc(float(u), float(v), float(r)))
        return out


@dataclass(frozen=True)
class Disc:
    """A ball's image: centre (u, v) and radius r in raw pixels."""

    u: float
    v: float
    r: float


def paint(discs: list[Disc], height: int, width: int, patch: bool = True) -> np.ndarray:
    """The bayer_rggb8 image of ``discs`` (antialiased, 1/2**SHIFT px) on the dark background.

    patch: draw on an RGB patch around the discs only, the rest of the frame being the uniform
    background: the same pixels as the whole frame drawn and mosaicked (cv2's fixed-point
    discs shifted by whole pixels; the patch starts on an even pixel, so its Bayer phase is the
    frame's; test_drawn_camera), for a small part of the cost (~0.14 against ~0.38 ms per
    image, docs/results.md).
    """
    out = np.full((height, width), BACKGROUND, np.uint8)
    if not discs:
        return out
    x0, y0, x1, y1 = 0, 0, width, height
    if patch:   # every pixel an antialiased edge may touch, from an even pixel
        x0 = max(0, int(math.floor(min(d.u - d.r for d in discs))) - PATCH_PAD) & ~1
        y0 = max(0, int(math.floor(min(d.v - d.r for d in discs))) - PATCH_PAD) & ~1
        x1 = min(width, int(math.ceil(max(d.u + d.r for d in discs))) + PATCH_PAD)
        y1 = min(height, int(math.ceil(max(d.v + d.r for d in discs))) + PATCH_PAD)
        if x1 <= x0 or y1 <= y0:
            return out
    rgb = np.full((y1 - y0, x1 - x0, 3), BACKGROUND, np.uint8)
    for d in discs:
        centre = (int(round(d.u * 2**SHIFT)) - (x0 << SHIFT),
                  int(round(d.v * 2**SHIFT)) - (y0 << SHIFT))
        cv2.circle(rgb, centre, int(round(d.r * 2**SHIFT)), BALL_RGB, -1, cv2.LINE_AA, SHIFT)
    out[y0:y1, x0:x1] = mosaic_rggb(rgb)
    return out
