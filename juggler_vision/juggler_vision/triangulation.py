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

The processor runs this once per ball per camera frame, so `StereoRig.triangulate` computes it
on plain Python floats (numpy's per-call overhead on 4x4 and 4x3 arrays was most of its cost):
the DLT's singular vector by power iteration on adj(A) adj(A)^T (`dlt_floats`), the
Gauss-Newton step and the covariance by 3x3 cofactors. ``float_path=False`` keeps the numpy
formulation (SVD), which the tests pin the float path to; the float path hands the cases it
cannot decide (near-parallel rays, a point near infinity, slow convergence) to the SVD.

Projection matrices are ROS CameraInfo P (rectified: both have the same left 3x3 and the right
P[0,3] = -fx * baseline). They map points in the left rectified camera frame to pixels; pass the
camera pose to `StereoRig` to triangulate straight into the world frame.
"""

from __future__ import annotations

import math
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


def _adjugate4(a: tuple[tuple[float, ...], ...]) -> tuple[tuple[float, ...], ...]:
    """adj(A) = det(A) A^-1 of a 4x4 (rows), from the 2x2 minors of rows (0, 1) and (2, 3)."""
    (a00, a01, a02, a03), (a10, a11, a12, a13), (a20, a21, a22, a23), (a30, a31, a32, a33) = a
    s0, s1, s2 = a00 * a11 - a10 * a01, a00 * a12 - a10 * a02, a00 * a13 - a10 * a03
    s3, s4, s5 = a01 * a12 - a11 * a02, a01 * a13 - a11 * a03, a02 * a13 - a12 * a03
    c0, c1, c2 = a20 * a31 - a30 * a21, a20 * a32 - a30 * a22, a20 * a33 - a30 * a23
    c3, c4, c5 = a21 * a32 - a31 * a22, a21 * a33 - a31 * a23, a22 * a33 - a32 * a23
    return (
        (a11 * c5 - a12 * c4 + a13 * c3, -a01 * c5 + a02 * c4 - a03 * c3,
         a31 * s5 - a32 * s4 + a33 * s3, -a21 * s5 + a22 * s4 - a23 * s3),
        (-a10 * c5 + a12 * c2 - a13 * c1, a00 * c5 - a02 * c2 + a03 * c1,
         -a30 * s5 + a32 * s2 - a33 * s1, a20 * s5 - a22 * s2 + a23 * s1),
        (a10 * c4 - a11 * c2 + a13 * c0, -a00 * c4 + a01 * c2 - a03 * c0,
         a30 * s4 - a31 * s2 + a33 * s0, -a20 * s4 + a21 * s2 - a23 * s0),
        (-a10 * c3 + a11 * c1 - a12 * c0, a00 * c3 - a01 * c1 + a02 * c0,
         -a30 * s3 + a31 * s1 - a32 * s0, a20 * s3 - a21 * s1 + a22 * s0),
    )


Rows = tuple[tuple[float, ...], ...]


def _dlt_row(c: float, p_c: tuple[float, ...], p_w: tuple[float, ...]) -> tuple[float, ...]:
    """One DLT row c P^3 - P^i, scaled to unit length (as `triangulate_dlt` scales it)."""
    r0, r1, r2, r3 = c * p_w[0] - p_c[0], c * p_w[1] - p_c[1], c * p_w[2] - p_c[2], \
        c * p_w[3] - p_c[3]
    n = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2 + r3 * r3)
    return r0 / n, r1 / n, r2 / n, r3 / n


#: power iterations before the float DLT gives up on a pair (hands it to the SVD)
_MAX_ITERATIONS = 12
#: successive unit vectors this close (max abs component difference) count as converged
_CONVERGED = 1e-14


def dlt_floats(p_left: Rows, p_right: Rows, uv_left, uv_right) -> tuple[float, float, float] | None:
    """`triangulate_dlt` on plain floats (P as row tuples); None when it cannot decide.

    The DLT point is the right singular vector v_4 of A (unit rows) for the smallest singular
    value. With A = U S V^T, adj(A) = det(A) A^-1 = sum_k c_k v_k u_k^T (c_k the product of the
    other three singular values, up to one sign), so B = adj(A) adj(A)^T = sum_k c_k^2 v_k v_k^T:
    v_4 is B's dominant eigenvector, and power iteration gains (s_4 / s_3)^2 per step (under
    1e-3 at the processor's centroid noise: two or three steps). None (the caller takes the
    SVD, which then decides exactly) when the iteration does not converge in _MAX_ITERATIONS,
    when s_3 may be below the SVD's 1e-9 s_1 (the bound s_3 >= c_4 / 2, rows of unit length),
    or when the point is nearly at infinity.
    """
    (ul, vl), (ur, vr) = uv_left, uv_right
    a = (_dlt_row(ul, p_left[0], p_left[2]), _dlt_row(vl, p_left[1], p_left[2]),
         _dlt_row(ur, p_right[0], p_right[2]), _dlt_row(vr, p_right[1], p_right[2]))
    (d00, d01, d02, d03), (d10, d11, d12, d13), (d20, d21, d22, d23), (d30, d31, d32, d33) = \
        _adjugate4(a)
    b00 = d00 * d00 + d01 * d01 + d02 * d02 + d03 * d03
    b01 = d00 * d10 + d01 * d11 + d02 * d12 + d03 * d13
    b02 = d00 * d20 + d01 * d21 + d02 * d22 + d03 * d23
    b03 = d00 * d30 + d01 * d31 + d02 * d32 + d03 * d33
    b11 = d10 * d10 + d11 * d11 + d12 * d12 + d13 * d13
    b12 = d10 * d20 + d11 * d21 + d12 * d22 + d13 * d23
    b13 = d10 * d30 + d11 * d31 + d12 * d32 + d13 * d33
    b22 = d20 * d20 + d21 * d21 + d22 * d22 + d23 * d23
    b23 = d20 * d30 + d21 * d31 + d22 * d32 + d23 * d33
    b33 = d30 * d30 + d31 * d31 + d32 * d32 + d33 * d33
    b = ((b00, b01, b02, b03), (b01, b11, b12, b13), (b02, b12, b22, b23), (b03, b13, b23, b33))
    # start from B's column of the largest diagonal: c_4^2 v_4 v_4j dominates it
    y0, y1, y2, y3 = b[max(range(4), key=lambda j: b[j][j])]
    n = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3)
    if not n > 0.0:
        return None
    y0, y1, y2, y3 = y0 / n, y1 / n, y2 / n, y3 / n
    for _ in range(_MAX_ITERATIONS):
        z0 = b00 * y0 + b01 * y1 + b02 * y2 + b03 * y3
        z1 = b01 * y0 + b11 * y1 + b12 * y2 + b13 * y3
        z2 = b02 * y0 + b12 * y1 + b22 * y2 + b23 * y3
        z3 = b03 * y0 + b13 * y1 + b23 * y2 + b33 * y3
        c4_squared = z0 * y0 + z1 * y1 + z2 * y2 + z3 * y3    # Rayleigh quotient: c_4^2
        n = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2 + z3 * z3)
        z0, z1, z2, z3 = z0 / n, z1 / n, z2 / n, z3 / n
        step = max(abs(z0 - y0), abs(z1 - y1), abs(z2 - y2), abs(z3 - y3))
        y0, y1, y2, y3 = z0, z1, z2, z3
        if step < _CONVERGED:
            break
    else:
        return None
    if not c4_squared >= 1e-12 or abs(y3) < 1e-9 * math.sqrt(y0 * y0 + y1 * y1 + y2 * y2):
        return None
    return y0 / y3, y1 / y3, y2 / y3


def inv3_floats(m: Rows) -> Rows:
    """Inverse of a 3x3 (rows) by cofactors, on floats (`inv3` on numpy arrays)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c00 + b * c01 + c * c02
    return ((c00 / det, (c * h - b * i) / det, (b * f - c * e) / det),
            (c01 / det, (a * i - c * g) / det, (c * d - a * f) / det),
            (c02 / det, (b * g - a * h) / det, (a * e - b * d) / det))


def _normal_matrix(j: Rows) -> Rows:
    """J^T J (3x3) of the n x 3 Jacobian J (rows)."""
    s00 = s01 = s02 = s11 = s12 = s22 = 0.0
    for j0, j1, j2 in j:
        s00 += j0 * j0
        s01 += j0 * j1
        s02 += j0 * j2
        s11 += j1 * j1
        s12 += j1 * j2
        s22 += j2 * j2
    return (s00, s01, s02), (s01, s11, s12), (s02, s12, s22)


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
        # the same rows as float tuples, for the float path (see the module doc)
        self.p_left_rows: Rows = tuple(map(tuple, pl.tolist()))
        self.p_right_rows: Rows = tuple(map(tuple, pr.tolist()))

    def project_floats(self, x: float, y: float, z: float
                       ) -> tuple[float, float, float, float, float, float]:
        """(u_l, v_l, u_r, v_r, w_l, w_r) of the point (x, y, z): pixels and depths (P^3 [x; 1]);
        the pixels are NaN for a point in a camera's focal plane (w = 0)."""
        (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = self.p_left_rows
        wl = c0 * x + c1 * y + c2 * z + c3
        (d0, d1, d2, d3), (e0, e1, e2, e3), (f0, f1, f2, f3) = self.p_right_rows
        wr = f0 * x + f1 * y + f2 * z + f3
        if wl == 0.0 or wr == 0.0:
            return math.nan, math.nan, math.nan, math.nan, wl, wr
        return ((a0 * x + a1 * y + a2 * z + a3) / wl, (b0 * x + b1 * y + b2 * z + b3) / wl,
                (d0 * x + d1 * y + d2 * z + d3) / wr, (e0 * x + e1 * y + e2 * z + e3) / wr,
                wl, wr)

    def _jacobian_floats(self, x: float, y: float, z: float
                         ) -> tuple[tuple[float, float, float, float], Rows]:
        """(u_l, v_l, u_r, v_r) at (x, y, z) and `jacobian` there as four row tuples."""
        ul, vl, ur, vr, wl, wr = self.project_floats(x, y, z)
        rows = []
        for (pu, pv, pw), u, v, w in ((self.p_left_rows, ul, vl, wl),
                                      (self.p_right_rows, ur, vr, wr)):
            rows.append(((pu[0] - u * pw[0]) / w, (pu[1] - u * pw[1]) / w, (pu[2] - u * pw[2]) / w))
            rows.append(((pv[0] - v * pw[0]) / w, (pv[1] - v * pw[1]) / w, (pv[2] - v * pw[2]) / w))
        return (ul, vl, ur, vr), tuple(rows)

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

    def velocity_sensitivity(self, x: np.ndarray, dt_left: float, dt_right: float,
                             float_path: bool = True) -> np.ndarray:
        """B (3x3, seconds): the point triangulated from exposures at t + dt_left and t + dt_right.

        Free-running cameras expose a moving ball at two places. To first order each camera sees
        x(t) + v dt_cam, so its pixels move by J_cam v dt_cam, and the maximum-likelihood point
        moves by (J^T J)^-1 J^T diag(dt) J v: the triangulated point is x(t) + B v. For a
        rectified pair the depth part is large (a lateral speed changes the disparity), which is
        why the observer must take it into account. Zero when dt_left = dt_right = 0.
        float_path: on plain floats (the module doc), False: numpy.
        """
        if float_path:
            x0, x1, x2 = (float(c) for c in x)
            _, j = self._jacobian_floats(x0, x1, x2)
            m = inv3_floats(_normal_matrix(j))
            # J^T diag(dt) J: each camera's two rows weighted by its exposure offset
            (l00, l01, l02), (l10, l11, l12), (l20, l21, l22) = _normal_matrix(j[:2])
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = _normal_matrix(j[2:])
            d = ((dt_left * l00 + dt_right * r00, dt_left * l01 + dt_right * r01,
                  dt_left * l02 + dt_right * r02),
                 (dt_left * l10 + dt_right * r10, dt_left * l11 + dt_right * r11,
                  dt_left * l12 + dt_right * r12),
                 (dt_left * l20 + dt_right * r20, dt_left * l21 + dt_right * r21,
                  dt_left * l22 + dt_right * r22))
            return np.array([[ma[0] * d[0][b] + ma[1] * d[1][b] + ma[2] * d[2][b]
                              for b in range(3)] for ma in m])
        j = self.jacobian(np.asarray(x, dtype=float))
        offsets = np.array([dt_left, dt_left, dt_right, dt_right])[:, None]
        return inv3(j.T @ j)[0] @ j.T @ (offsets * j)

    def triangulate(
        self, uv_left, uv_right, sigma_px: float = 0.5, refine: bool = True,
        float_path: bool = True,
    ) -> StereoPoint:
        """3-D point, its covariance for pixel noise sigma_px per coordinate, reprojection error.

        float_path: on plain floats (see the module doc); False: the numpy formulation."""
        if float_path:
            return self._triangulate_floats(uv_left, uv_right, sigma_px, refine)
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

    def _triangulate_floats(self, uv_left, uv_right, sigma_px: float, refine: bool
                            ) -> StereoPoint:
        """`triangulate` on floats: the same DLT point, Gauss-Newton step and covariance."""
        z = (float(uv_left[0]), float(uv_left[1]), float(uv_right[0]), float(uv_right[1]))
        try:
            return self._gauss_newton_floats(z, sigma_px, refine)
        except ZeroDivisionError:   # a point in a camera's focal plane: numpy's inf and NaN
            return self.triangulate(uv_left, uv_right, sigma_px, refine, float_path=False)

    def _gauss_newton_floats(self, z: tuple[float, float, float, float], sigma_px: float,
                             refine: bool) -> StereoPoint:
        x = dlt_floats(self.p_left_rows, self.p_right_rows, z[:2], z[2:])
        if x is None:    # undecided: the SVD (raises ValueError for parallel rays)
            x = tuple(triangulate_dlt(self.p_left, self.p_right, z[:2], z[2:]).tolist())
        x0, x1, x2 = x
        uv, j = self._jacobian_floats(x0, x1, x2)
        if refine:
            # One Gauss-Newton step on the reprojection error: DLT -> maximum likelihood point.
            (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = inv3_floats(_normal_matrix(j))
            r = [zi - ui for zi, ui in zip(z, uv)]
            g0 = sum(ji[0] * ri for ji, ri in zip(j, r))
            g1 = sum(ji[1] * ri for ji, ri in zip(j, r))
            g2 = sum(ji[2] * ri for ji, ri in zip(j, r))
            x0 += m00 * g0 + m01 * g1 + m02 * g2
            x1 += m10 * g0 + m11 * g1 + m12 * g2
            x2 += m20 * g0 + m21 * g1 + m22 * g2
            uv, j = self._jacobian_floats(x0, x1, x2)
        s2 = sigma_px * sigma_px
        cov = [[s2 * c for c in row] for row in inv3_floats(_normal_matrix(j))]
        r2 = sum((zi - ui) ** 2 for zi, ui in zip(z, uv))
        return StereoPoint(np.array([x0, x1, x2]), np.array(cov), math.sqrt(r2 / 4.0))
