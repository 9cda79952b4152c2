"""Stereo triangulation of a ball centroid pair, with its covariance (Rizzi & Koditschek sec. 2.3).

The paper's "triangulator" turns the two cameras' blob centroids into the ball position b_j that
eq. (2) observes (b_j = C w_j). Here:

* linear DLT: each image gives two rows u P^3 - P^1, v P^3 - P^2 of A with A [X; 1] = 0; the
  solution is the right singular vector of the smallest singular value. Works for any pair of
  3x4 projections, rectified or not;
* one Gauss-Newton step on the reprojection error, which turns the DLT point into the
  maximum-likelihood point under isotropic pixel noise (for rectified rigs the two nearly agree);
* covariance: first-order propagation of isotropic pixel noise sigma through the projection,
  Sigma_X = sigma^2 (J^T J)^-1 with J = d(u_l, v_l, u_r, v_r)/dX (4x3).

Projection matrices are ROS CameraInfo P (rectified: both have the same left 3x3 and the right
P[0,3] = -fx * baseline). They map points in the left rectified camera frame to pixels; pass the
camera pose to `StereoRig` to triangulate straight into the world frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def validate_projection(p: np.ndarray, name: str = 'P') -> np.ndarray:
    """Return P as a float (3, 4) array, or raise ValueError saying what was expected."""
    arr = np.asarray(p, dtype=float)
    if arr.shape == (12,):
        arr = arr.reshape(3, 4)  # CameraInfo.p is a flat row-major float64[12]
    if arr.shape != (3, 4):
        raise ValueError(
            f"{name}: expected a 3x4 projection matrix (or 12 values), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name}: expected finite values, got {arr.tolist()}')
    if abs(np.linalg.det(arr[:, :3])) < 1e-12:
        raise ValueError(
            f'{name}: expected a non-singular left 3x3 (fx, fy != 0), got {arr.tolist()}; '
            'an all-zero P means the camera is not calibrated'
        )
    return arr


def validate_transform(t: np.ndarray, name: str = 'T') -> np.ndarray:
    arr = np.asarray(t, dtype=float)
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"{name}: expected a finite 4x4 homogeneous transform, got shape {arr.shape}"
        )
    if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0]) or not np.allclose(
        arr[:3, :3] @ arr[:3, :3].T, np.eye(3), atol=1e-6
    ):
        raise ValueError(
            f"{name}: expected a rigid transform (rotation + translation, last row 0 0 0 1)"
        )
    return arr


def inv3(m: np.ndarray) -> tuple[np.ndarray, float]:
    """Inverse and determinant of a 3x3 matrix by cofactors (cheaper than numpy's LAPACK call)."""
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c00 + b * c01 + c * c02
    inv = np.array(
        [
            [c00, c * h - b * i, b * f - c * e],
            [c01, a * i - c * g, c * d - a * f],
            [c02, b * g - a * h, a * e - b * d],
        ]
    )
    return inv / det, det


def project(p: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Pixel (u, v) of the 3-D point x under the 3x4 projection p (pinhole)."""
    h = p[:, :3] @ x + p[:, 3]
    return h[:2] / h[2]


def triangulate_dlt(p_left: np.ndarray, p_right: np.ndarray, uv_left, uv_right) -> np.ndarray:
    """Linear (DLT/SVD) triangulation; raises ValueError for a point at infinity."""
    ul, vl = uv_left
    ur, vr = uv_right
    a = np.stack(
        [
            ul * p_left[2] - p_left[0],
            vl * p_left[2] - p_left[1],
            ur * p_right[2] - p_right[0],
            vr * p_right[2] - p_right[1],
        ]
    )
    # Row scaling does not change the solution but keeps the SVD well conditioned.
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    _, sv, vt = np.linalg.svd(a)
    xh = vt[-1]
    if sv[2] < 1e-9 * sv[0] or abs(xh[3]) < 1e-12 * np.linalg.norm(xh[:3]):
        raise ValueError(
            f"rays are parallel or the views coincide (zero disparity): left {uv_left}, right "
            f"{uv_right}"
        )
    return xh[:3] / xh[3]


@dataclass(frozen=True)
class StereoPoint:
    position: np.ndarray  # (3,) metres, in the rig's output frame
    covariance: np.ndarray  # (3, 3) m^2
    reprojection_error: float  # RMS over the 4 image coordinates, px


class StereoRig:
    """A calibrated stereo pair: projection, triangulation and rectified-pair geometry.

    p_left, p_right: CameraInfo P of each camera (3x4 or 12 values), left rectified camera frame.
    camera_to_world: optional 4x4 pose of the left rectified camera frame in the world; with it
        every position in and out of this class is in the world frame.
    """

    def __init__(
        self,
        p_left: np.ndarray,
        p_right: np.ndarray,
        camera_to_world: np.ndarray | None = None,
    ) -> None:
        pl = validate_projection(p_left, 'P_left')
        pr = validate_projection(p_right, 'P_right')
        # Rectified pair: same intrinsics and rows; the baseline sits in P_right[0, 3].
        self.rectified = bool(
            np.allclose(pl[:, :3], pr[:, :3]) and np.allclose(pl[1:, 3], pr[1:, 3])
        )
        self.fx_baseline = float(pl[0, 3] - pr[0, 3]) if self.rectified else float('nan')
        self.fx = float(pl[0, 0])
        if camera_to_world is not None:
            world_to_camera = np.linalg.inv(validate_transform(camera_to_world, 'camera_to_world'))
            pl, pr = pl @ world_to_camera, pr @ world_to_camera
        self.p_left, self.p_right = pl, pr
        # Both cameras' rows stacked once, so projection and Jacobian are a few vector ops.
        self._uv_rows = np.vstack(
            [pl[:2], pr[:2]]
        )  # (4, 4): rows giving u_l, v_l, u_r, v_r numerators
        self._w_rows = np.vstack([pl[2], pl[2], pr[2], pr[2]])  # (4, 4): matching denominators

    def _project_all(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u_l, v_l, u_r, v_r) and their denominators (depths) for the 3-D point x."""
        w = self._w_rows[:, :3] @ x + self._w_rows[:, 3]
        return (self._uv_rows[:, :3] @ x + self._uv_rows[:, 3]) / w, w

    def project(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        return project(self.p_left, x), project(self.p_right, x)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """d(u_l, v_l, u_r, v_r)/dx, 4x3: rows (P^i - u P^3) / (P^3 [x; 1])."""
        uv, w = self._project_all(np.asarray(x, dtype=float))
        return (self._uv_rows[:, :3] - uv[:, None] * self._w_rows[:, :3]) / w[:, None]

    def disparity_range(self, depth_min: float, depth_max: float) -> tuple[float, float]:
        """Disparity u_l - u_r (px) of points at depths [depth_min, depth_max]: d = fx B / Z."""
        if not self.rectified:
            raise ValueError('disparity_range needs a rectified pair (same left 3x3 and rows)')
        return self.fx_baseline / depth_max, self.fx_baseline / depth_min

    def velocity_sensitivity(self, x: np.ndarray, dt_left: float, dt_right: float) -> np.ndarray:
        """B (3x3, seconds): the point triangulated from exposures at t + dt_left and t + dt_right.

        Free-running cameras expose a moving ball at two places. To first order each camera sees
        x(t) + v dt_cam, so its pixels move by J_cam v dt_cam, and the maximum-likelihood point
        moves by (J^T J)^-1 J^T diag(dt) J v: the triangulated point is x(t) + B v. For a
        rectified pair the depth part is large (a lateral speed changes the disparity), which is
        why the observer must take it into account. Zero when dt_left = dt_right = 0.
        """
        j = self.jacobian(np.asarray(x, dtype=float))
        offsets = np.array([dt_left, dt_left, dt_right, dt_right])[:, None]
        return inv3(j.T @ j)[0] @ j.T @ (offsets * j)

    def triangulate(
        self, uv_left, uv_right, sigma_px: float = 0.5, refine: bool = True
    ) -> StereoPoint:
        """3-D point, its covariance for pixel noise sigma_px per coordinate, reprojection error."""
        x = triangulate_dlt(self.p_left, self.p_right, uv_left, uv_right)
        z = np.array([uv_left[0], uv_left[1], uv_right[0], uv_right[1]], dtype=float)
        j = self.jacobian(x)
        jtj_inv = inv3(j.T @ j)[0]
        if refine:
            # One Gauss-Newton step on the reprojection error: DLT -> maximum likelihood point.
            x = x + jtj_inv @ (j.T @ (z - self._project_all(x)[0]))
            j = self.jacobian(x)
            jtj_inv = inv3(j.T @ j)[0]
        r = z - self._project_all(x)[0]
        return StereoPoint(x, sigma_px**2 * jtj_inv, float(np.sqrt(np.mean(r * r))))
