"""A serial chain's forward kinematics and Newton-Euler pass in plain floats. No ROS.

The same model as ``serial_chain`` (frames F_i = F_{i-1} . Trans(offset_i) . Rot(axis_i, q_i)) and
``chain_dynamics.ChainDynamics.rnea`` (eq. 1 of Nakashima et al. by recursive Newton-Euler), for
the torque loop's critical path: every quantity is a 3-vector or a 3x3 rotation, and numpy's
per-call overhead on arrays that small costs several times the arithmetic (docs/results.md,
"dynamics fast path" and issue 11). Tests pin both to the numpy model to 1e-12.

Vectors are float triples; a rotation is its three columns (the frame's x, y, z axes in world
coordinates). The last configuration's frames are kept, so a controller that needs the racket's
kinematics and the inverse dynamics at the same q does one forward-kinematics pass.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from juggler_description.serial_chain import SerialChain

Vec = tuple[float, float, float]
#: A rotation as its three columns (the frame's x, y, z axes in world coordinates).
Frame = tuple[Vec, Vec, Vec]
ZERO: Vec = (0.0, 0.0, 0.0)


def add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def add3(a: Vec, b: Vec, c: Vec) -> Vec:
    return (a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2])


def sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a: Vec, k: float) -> Vec:
    return (a[0] * k, a[1] * k, a[2] * k)


def dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rotate(frame: Frame, v: Vec) -> Vec:
    """R v for R given by its columns."""
    x, y, z = frame
    return (x[0] * v[0] + y[0] * v[1] + z[0] * v[2],
            x[1] * v[0] + y[1] * v[1] + z[1] * v[2],
            x[2] * v[0] + y[2] * v[1] + z[2] * v[2])


def compose(frame: Frame, local: Frame) -> Frame:
    """R R_local (columns): ``rotate(frame, column)`` of each column, written out."""
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = frame
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = local
    return ((x0 * a0 + y0 * a1 + z0 * a2, x1 * a0 + y1 * a1 + z1 * a2, x2 * a0 + y2 * a1 + z2 * a2),
            (x0 * b0 + y0 * b1 + z0 * b2, x1 * b0 + y1 * b1 + z1 * b2, x2 * b0 + y2 * b1 + z2 * b2),
            (x0 * c0 + y0 * c1 + z0 * c2, x1 * c0 + y1 * c1 + z1 * c2, x2 * c0 + y2 * c1 + z2 * c2))


def axis_frame(axis: Vec, angle: float) -> Frame:
    """Rodrigues, R = I + sin(a) K + (1 - cos(a)) K^2 for the unit ``axis`` (columns)."""
    s, c = math.sin(angle), math.cos(angle)
    k = 1.0 - c
    x, y, z = axis
    return ((c + k * x * x, k * x * y + s * z, k * x * z - s * y),
            (k * x * y - s * z, c + k * y * y, k * y * z + s * x),
            (k * x * z + s * y, k * y * z - s * x, c + k * z * z))


def _floats(values: Sequence[float]) -> list[float]:
    """Python floats (one C call for an array: iterating it would make numpy scalars)."""
    return np.asarray(values, dtype=float).tolist()


def _vec(v: Sequence[float]) -> Vec:
    return (float(v[0]), float(v[1]), float(v[2]))


def _columns(m) -> Frame:
    return (_vec(m[:, 0]), _vec(m[:, 1]), _vec(m[:, 2]))


class ChainFrames:
    """World frames of one configuration: per joint (locked ones included) rotation, origin and
    axis, and the tool frame."""

    __slots__ = ('rotations', 'origins', 'axes', 'tool_rotation', 'tool_origin')

    def __init__(self, rotations: list[Frame], origins: list[Vec], axes: list[Vec],
                 tool_rotation: Frame, tool_origin: Vec) -> None:
        self.rotations, self.origins, self.axes = rotations, origins, axes
        self.tool_rotation, self.tool_origin = tool_rotation, tool_origin


class FloatChain:
    """The float form of a :class:`SerialChain`: its constants as float triples."""

    def __init__(self, chain: SerialChain) -> None:
        self.chain = chain
        self.active = chain.active
        self.n = len(chain.joints)
        self._offsets = [_vec(j.offset) for j in chain.joints]
        self._axes = [_vec(j.axis) for j in chain.joints]
        #: a locked joint's rotation is constant
        self._locked = [None if j.locked_at is None else axis_frame(self._axes[i], j.locked_at)
                        for i, j in enumerate(chain.joints)]
        # (mass, com in the link frame, inertia about the com in the link frame as columns)
        self._links = [(float(j.link.mass), _vec(j.link.com), _columns(j.link.inertia))
                       for j in chain.joints]
        self._tool_offset = _vec(chain.tool_offset)
        self._tool_rotation = _columns(chain.tool_rotation)
        self._last: tuple[tuple[float, ...], ChainFrames] | None = None

    def full(self, values: Sequence[float]) -> list[float]:
        """Active-joint values (angles, rates, accelerations) for all joints, 0 at locked ones."""
        out = [0.0] * self.n
        for i, v in zip(self.active, _floats(values)):
            out[i] = v
        return out

    def frames(self, q: Sequence[float]) -> ChainFrames:
        """Forward kinematics at the active joint angles q (the last one's is kept)."""
        key = tuple(_floats(q))
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        angles = self.full(key)
        r: Frame = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        p = ZERO
        rotations, origins, axes = [], [], []
        for i in range(self.n):
            p = add(p, rotate(r, self._offsets[i]))
            axes.append(rotate(r, self._axes[i]))   # Rot(axis) leaves the axis where it is
            local = self._locked[i]
            r = compose(r, axis_frame(self._axes[i], angles[i]) if local is None else local)
            rotations.append(r)
            origins.append(p)
        frames = ChainFrames(rotations, origins, axes, compose(r, self._tool_rotation),
                             add(p, rotate(r, self._tool_offset)))
        self._last = (key, frames)
        return frames

    def motion(self, frames: ChainFrames, rates: list[float], accs: list[float],
               base_acc: Vec = ZERO) -> tuple[list[Vec], list[Vec], list[Vec]]:
        """Per joint (all, full rates and accelerations): the angular velocity and acceleration of
        its link and the acceleration of its origin, the base accelerating at ``base_acc``.

        Each joint origin is fixed in the previous link, so it is carried by that link's motion;
        then the joint adds z qd to omega and z qdd + omega x z qd to its derivative.
        """
        # written out per component (the same operations in the same order as with the vector
        # helpers, so the same bits): the helpers' calls cost more than the arithmetic
        wx = wy = wz = ax_ = ay_ = az_ = px = py = pz = 0.0      # omega, omega_dot, prev
        gx, gy, gz = base_acc                                      # the origin's acceleration
        omegas, omega_dots, accs_out = [], [], []
        origins, axes = frames.origins, frames.axes
        for i in range(self.n):
            o = origins[i]
            dx, dy, dz = o[0] - px, o[1] - py, o[2] - pz
            ux, uy, uz = wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx  # omega x d
            gx = gx + (ay_ * dz - az_ * dy) + (wy * uz - wz * uy)
            gy = gy + (az_ * dx - ax_ * dz) + (wz * ux - wx * uz)
            gz = gz + (ax_ * dy - ay_ * dx) + (wx * uy - wy * ux)
            zx, zy, zz = axes[i]
            rate, acc_i = rates[i], accs[i]
            qx, qy, qz = zx * rate, zy * rate, zz * rate
            ax_ = ax_ + zx * acc_i + (wy * qz - wz * qy)
            ay_ = ay_ + zy * acc_i + (wz * qx - wx * qz)
            az_ = az_ + zz * acc_i + (wx * qy - wy * qx)
            wx, wy, wz = wx + qx, wy + qy, wz + qz
            omegas.append((wx, wy, wz))
            omega_dots.append((ax_, ay_, az_))
            accs_out.append((gx, gy, gz))
            px, py, pz = o
        return omegas, omega_dots, accs_out

    def rnea(self, q: Sequence[float], qd: Sequence[float], qdd: Sequence[float],
             gravity: float) -> list[float]:
        """tau of the active joints = M qdd + C qd + N, no friction (``ChainDynamics.rnea``):
        gravity an upward acceleration ``gravity`` of the base; backward pass: the force and moment
        (about the joint origin) each joint transmits outboard, tau_i = z_i . moment_i."""
        frames = self.frames(q)
        omegas, omega_dots, accs = self.motion(frames, self.full(qd), self.full(qdd),
                                               (0.0, 0.0, gravity))
        forces, moments, offsets = [], [], []
        inertia_times = self._inertia_times
        for i in range(self.n):
            mass, com, inertia = self._links[i]
            r = frames.rotations[i]
            omega, omega_dot = omegas[i], omega_dots[i]
            wx, wy, wz = omega
            bx, by, bz = omega_dot
            gx, gy, gz = accs[i]
            c = cx, cy, cz = rotate(r, com)
            ux, uy, uz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx   # omega x c
            f = fx, fy, fz = ((gx + (by * cz - bz * cy) + (wy * uz - wz * uy)) * mass,
                              (gy + (bz * cx - bx * cz) + (wz * ux - wx * uz)) * mass,
                              (gz + (bx * cy - by * cx) + (wx * uy - wy * ux)) * mass)
            forces.append(f)
            ix, iy, iz = inertia_times(r, inertia, omega_dot)
            jx, jy, jz = inertia_times(r, inertia, omega)
            moments.append((ix + (wy * jz - wz * jy) + (cy * fz - cz * fy),
                            iy + (wz * jx - wx * jz) + (cz * fx - cx * fz),
                            iz + (wx * jy - wy * jx) + (cx * fy - cy * fx)))
            offsets.append(c)
        tau = [0.0] * self.n
        f_out = n_out = ZERO
        o_out = frames.origins[-1]
        for i in reversed(range(self.n)):
            o = frames.origins[i]
            n_out = add3(moments[i], n_out, cross(sub(o_out, o), f_out))
            f_out = add(forces[i], f_out)
            o_out = o
            tau[i] = dot(frames.axes[i], n_out)
        return [tau[i] for i in self.active]

    def mass_matrix(self, q: Sequence[float]) -> list[list[float]]:
        """M(q) of the active joints (eq. 1's inertia matrix; ``ChainDynamics.mass_matrix``) by the
        composite-rigid-body algorithm on the kept frames, one pass from the tip.

        Composite C_j = links j..n (rigid when only joint j accelerates), kept about the world
        origin: mass m, first moment h = sum m_k c_k and inertia J = sum I_k + m_k (|c_k|^2 E -
        c_k c_k^T). A unit acceleration of joint j (axis z_j through o_j, the chain at rest)
        needs the force F_j = z_j x h - m (z_j x o_j) and the moment about the origin
        N_j = J z_j - h x (z_j x o_j); joint i <= j carries M_ij = z_i . (N_j - o_i x F_j)
        = z_i . N_j - F_j . (z_i x o_i). Locked joints' links join the composites, their
        columns are not coordinates.
        """
        frames = self.frames(q)
        mass_c, h = 0.0, ZERO
        jxx = jyy = jzz = jxy = jxz = jyz = 0.0
        columns: dict[int, tuple[Vec, Vec]] = {}
        screws: dict[int, tuple[Vec, Vec]] = {}
        active = set(self.active)
        for i in reversed(range(self.n)):
            mass, com, inertia = self._links[i]
            r = frames.rotations[i]
            cx, cy, cz = c = add(frames.origins[i], rotate(r, com))
            ri = compose(r, inertia)             # columns of R I; R I R^T below
            x, y, z = r
            jxx += ri[0][0] * x[0] + ri[1][0] * y[0] + ri[2][0] * z[0] + mass * (cy * cy + cz * cz)
            jyy += ri[0][1] * x[1] + ri[1][1] * y[1] + ri[2][1] * z[1] + mass * (cx * cx + cz * cz)
            jzz += ri[0][2] * x[2] + ri[1][2] * y[2] + ri[2][2] * z[2] + mass * (cx * cx + cy * cy)
            jxy += ri[0][0] * x[1] + ri[1][0] * y[1] + ri[2][0] * z[1] - mass * cx * cy
            jxz += ri[0][0] * x[2] + ri[1][0] * y[2] + ri[2][0] * z[2] - mass * cx * cz
            jyz += ri[0][1] * x[2] + ri[1][1] * y[2] + ri[2][1] * z[2] - mass * cy * cz
            mass_c += mass
            h = add(h, scale(c, mass))
            if i not in active:
                continue
            a = frames.axes[i]
            ao = cross(a, frames.origins[i])
            ja = (jxx * a[0] + jxy * a[1] + jxz * a[2], jxy * a[0] + jyy * a[1] + jyz * a[2],
                  jxz * a[0] + jyz * a[1] + jzz * a[2])
            columns[i] = (sub(cross(a, h), scale(ao, mass_c)), sub(ja, cross(h, ao)))
            screws[i] = (a, ao)
        order = self.active
        m = [[0.0] * len(order) for _ in order]
        for col, j in enumerate(order):
            force, moment = columns[j]
            for row in range(col + 1):
                a, ao = screws[order[row]]
                m[row][col] = m[col][row] = dot(a, moment) - dot(force, ao)
        return m

    def forward_dynamics(self, q: Sequence[float], qd: Sequence[float], tau: Sequence[float],
                         gravity: float, damping: Sequence[float]) -> list[float]:
        """qdd = M^-1 (tau - C qd - N - D qd) of the active joints
        (``ChainDynamics.forward_dynamics``): the bias by :meth:`rnea` at zero acceleration and
        M by :meth:`mass_matrix`, both on one forward-kinematics pass, solved by Cholesky."""
        rates = _floats(qd)
        bias = self.rnea(q, rates, [0.0] * len(rates), gravity)
        rhs = [t - b - d * v for t, b, d, v in zip(_floats(tau), bias, _floats(damping), rates)]
        return solve_spd(self.mass_matrix(q), rhs)

    @staticmethod
    def _inertia_times(r: Frame, inertia: Frame, v: Vec) -> Vec:
        """(R I R^T) v, without forming the world inertia (written out: the same operations as
        rotate(r, rotate(inertia, (r_x . v, r_y . v, r_z . v))))."""
        x, y, z = r
        v0, v1, v2 = v
        a = x[0] * v0 + x[1] * v1 + x[2] * v2
        b = y[0] * v0 + y[1] * v1 + y[2] * v2
        c = z[0] * v0 + z[1] * v1 + z[2] * v2
        i0, i1, i2 = inertia
        e0 = i0[0] * a + i1[0] * b + i2[0] * c
        e1 = i0[1] * a + i1[1] * b + i2[1] * c
        e2 = i0[2] * a + i1[2] * b + i2[2] * c
        return (x[0] * e0 + y[0] * e1 + z[0] * e2,
                x[1] * e0 + y[1] * e1 + z[1] * e2,
                x[2] * e0 + y[2] * e1 + z[2] * e2)


def solve_spd(m: list[list[float]], b: list[float]) -> list[float]:
    """x with m x = b for a symmetric positive-definite m (Cholesky, m = L L^T); a matrix that is
    not positive definite (no mass matrix is) is refused."""
    n = len(b)
    low: list[list[float]] = []
    for i in range(n):
        li = [0.0] * n
        mi = m[i]
        for j in range(i + 1):
            lj = li if j == i else low[j]
            s = mi[j]
            for k in range(j):
                s -= li[k] * lj[k]
            if j < i:
                li[j] = s / lj[j]
            elif s > 0.0:
                li[i] = math.sqrt(s)
            else:
                raise ValueError(f'not positive definite: pivot {s!r} at {i}')
        low.append(li)
    y = [0.0] * n
    for i in range(n):
        s, li = b[i], low[i]
        for k in range(i):
            s -= li[k] * y[k]
        y[i] = s / li[i]
    for i in reversed(range(n)):
        s = y[i]
        for k in range(i + 1, n):
            s -= low[k][i] * y[k]
        y[i] = s / low[i][i]
    return y


_CACHE: dict[int, tuple[SerialChain, FloatChain]] = {}


def float_chain(chain: SerialChain) -> FloatChain:
    """The one FloatChain of ``chain`` (shared, so its kept frames are shared too)."""
    entry = _CACHE.get(id(chain))
    if entry is None or entry[0] is not chain:
        if len(_CACHE) >= 16:   # chains loaded by the many (tests, identification) are let go
            _CACHE.clear()
        entry = (chain, FloatChain(chain))
        _CACHE[id(chain)] = entry
    return entry[1]


__all__ = ['ChainFrames', 'FloatChain', 'Frame', 'Vec', 'add', 'add3', 'axis_frame', 'compose',
           'cross', 'dot', 'float_chain', 'rotate', 'scale', 'solve_spd', 'sub']
