"""A camera's lens distortion and rectification from its CameraInfo (K, D, R, P), for centroids.

A real camera driver publishes the raw (distorted) image and, in ``camera_info``, the calibration
that maps it to the rectified image: K (raw intrinsics), D (distortion, ``distortion_model``
``plumb_bob``: k1 k2 p1 p2 k3, or ``rational_polynomial``: k1 k2 p1 p2 k3 k4 k5 k6), R (rotation
to the rectified frame) and P (rectified projection, what triangulation uses). The paper's
processing only needs the ball's centroid, so instead of rectifying whole images (cv2.remap,
every pixel) the blob is found in the raw image and only its centroid is mapped, with
``cv2.undistortPoints(uv, K, D, R=R, P=P)`` (one point; the two costs side by side are in
docs/results.md, ``python -m juggler_vision.bench``). The centroid of the distorted
blob differs from the image of the ball's centre only to second order in the blob radius (the
distortion is smooth over the blob's ~10 px).

The other way (:meth:`LensModel.raw_pixel`: rectified -> raw) places the search windows around
a ball predicted in rectified coordinates: the ray R^T P[:3,:3]^-1 [u v 1] projected through K
and D by ``cv2.projectPoints``.

A camera with D all zero (or empty) and R = I, P[:3,:3] = K is the identity here, and costs
nothing. No ROS import: the camera_info arrives as its fields.
"""

from __future__ import annotations

import cv2
import numpy as np

#: undistortPoints' default (5 fixed-point iterations) leaves ~0.5 px at a strong lens's corners;
#: iterating to 1e-10 (normalised units, ~1e-7 px) takes 10-20 iterations
_ITERATION = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-10)
#: distortion models this module reads, with how many D coefficients each has (at least)
DISTORTION_MODELS = {'plumb_bob': 5, 'rational_polynomial': 8}


class LensModel:
    """Raw <-> rectified pixel mapping of one camera.

    k, d, r, p: CameraInfo K (9), D (any length), R (9), P (12); distortion_model as published.
    An all-zero K or R (an uncalibrated driver leaves them zero) means "raw is rectified": then
    K is taken from P and R is the identity.
    """

    def __init__(self, k, d, r, p, distortion_model: str, side: str = 'camera') -> None:
        p3 = np.asarray(p, float).reshape(3, 4)[:, :3]
        k3 = np.asarray(k, float).reshape(3, 3) if len(k) == 9 else np.zeros((3, 3))
        r3 = np.asarray(r, float).reshape(3, 3) if len(r) == 9 else np.zeros((3, 3))
        d = np.asarray(d, float).ravel()
        if not (np.all(np.isfinite(k3)) and np.all(np.isfinite(r3)) and np.all(np.isfinite(d))):
            raise ValueError(f'{side} camera_info K, D or R is not finite')
        if not np.any(k3):
            k3 = p3.copy()
        if not np.any(r3):
            r3 = np.eye(3)
        if np.any(d):
            need = DISTORTION_MODELS.get(distortion_model)
            if need is None:
                raise ValueError(f'{side} camera_info distortion_model {distortion_model!r} is not '
                                 f'supported; expected one of {", ".join(DISTORTION_MODELS)} '
                                 '(or D all zero for an undistorted image)')
            if d.size < need:
                raise ValueError(f'{side} camera_info D has {d.size} coefficients, '
                                 f'{distortion_model} needs {need}')
        if abs(np.linalg.det(k3)) < 1e-12:
            raise ValueError(f'{side} camera_info K is singular ({k3.ravel().tolist()})')
        if not np.allclose(r3 @ r3.T, np.eye(3), atol=1e-6):
            raise ValueError(f'{side} camera_info R is not a rotation ({r3.ravel().tolist()})')
        self.k, self.d, self.r, self.p3 = k3, d, r3, p3
        self.identity = (not np.any(d) and np.allclose(r3, np.eye(3))
                         and np.allclose(k3, p3, atol=1e-9))
        self._p3_inv = np.linalg.inv(p3)
        self._rvec = np.zeros(3)

    def rectified_pixels(self, uv_raw: np.ndarray) -> np.ndarray:
        """(N, 2) raw-image pixels -> (N, 2) pixels of the rectified image that P describes."""
        uv = np.asarray(uv_raw, float).reshape(-1, 1, 2)
        if self.identity or uv.size == 0:
            return uv.reshape(-1, 2)
        return cv2.undistortPoints(uv, self.k, self.d, R=self.r, P=self.p3,
                                   criteria=_ITERATION).reshape(-1, 2)

    def raw_pixel(self, uv_rect) -> tuple[float, float] | None:
        """Rectified pixel -> raw-image pixel (None for a ray behind the camera)."""
        if self.identity:
            return float(uv_rect[0]), float(uv_rect[1])
        ray = self.r.T @ (self._p3_inv @ np.array([uv_rect[0], uv_rect[1], 1.0]))
        if ray[2] <= 0:
            return None
        uv, _ = cv2.projectPoints(ray.reshape(1, 1, 3), self._rvec, self._rvec, self.k, self.d)
        return float(uv[0, 0, 0]), float(uv[0, 0, 1])


def lens_from_camera_info(info, side: str = 'camera') -> LensModel:
    """LensModel from a duck-typed sensor_msgs/CameraInfo."""
    return LensModel(list(info.k), list(info.d), list(info.r), list(info.p),
                     info.distortion_model, side)
