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
    """R R_local (columns)."""
    return (rotate(frame, local[0]), rotate(frame, local[1]), rotate(frame, local[2]))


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
        omega = omega_dot = prev = ZERO
        acc = base_acc
        omegas, omega_dots, accs_out = [], [], []
        for i in range(self.n):
            o = frames.origins[i]
            d = sub(o, prev)
            acc = add3(acc, cross(omega_dot, d), cross(omega, cross(omega, d)))
            z = frames.axes[i]
            zqd = scale(z, rates[i])
            omega_dot = add3(omega_dot, scale(z, accs[i]), cross(omega, zqd))
            omega = add(omega, zqd)
            omegas.append(omega)
            omega_dots.append(omega_dot)
            accs_out.append(acc)
            prev = o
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
        for i in range(self.n):
            mass, com, inertia = self._links[i]
            r = frames.rotations[i]
            omega, omega_dot = omegas[i], omega_dots[i]
            c = rotate(r, com)
            f = scale(add3(accs[i], cross(omega_dot, c), cross(omega, cross(omega, c))), mass)
            forces.append(f)
            moments.append(add3(self._inertia_times(r, inertia, omega_dot),
                                cross(omega, self._inertia_times(r, inertia, omega)),
                                cross(c, f)))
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

    @staticmethod
    def _inertia_times(r: Frame, inertia: Frame, v: Vec) -> Vec:
        """(R I R^T) v, without forming the world inertia."""
        return rotate(r, rotate(inertia, (dot(r[0], v), dot(r[1], v), dot(r[2], v))))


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
           'cross', 'dot', 'float_chain', 'rotate', 'scale', 'sub']
