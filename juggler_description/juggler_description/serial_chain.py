"""A serial chain of revolute joints: description, forward kinematics, geometric Jacobian. No ROS
imports.

Frame convention (the one the wall-arm datasheet documents):

    F_i = F_{i-1} . Trans(offset_i) . Rot(axis_i, q_i),      F_0 = world (the arm's base),

so joint i's axis passes through the origin of F_i, and link i is rigid in F_i. A *locked* joint
(``locked_at`` set) keeps its angle: it is part of the chain's geometry but not a coordinate; all
the functions here take and return the *active* joint coordinates only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Array = np.ndarray


@dataclass(frozen=True)
class RigidBody:
    """Mass (kg), centre of mass (m) and inertia about the centre of mass (kg m^2, 3x3), in its
    frame."""

    mass: float
    com: Array
    inertia: Array

    def transformed(self, rotation: Array, offset: Array) -> RigidBody:
        """The same body seen from a frame in which its own frame sits at (rotation, offset)."""
        r = np.asarray(rotation, dtype=float)
        return RigidBody(self.mass, r @ self.com + offset, r @ self.inertia @ r.T)

    def combined(self, other: RigidBody) -> RigidBody:
        """Two bodies rigid in the same frame as one (parallel-axis theorem)."""
        m = self.mass + other.mass
        com = (self.mass * self.com + other.mass * other.com) / m
        inertia = np.zeros((3, 3))
        for body in (self, other):
            d = body.com - com
            inertia += body.inertia + body.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
        return RigidBody(m, com, inertia)


@dataclass(frozen=True)
class Joint:
    """One revolute joint and the link it moves."""

    name: str
    offset: Array
    axis: Array
    link: RigidBody
    locked_at: float | None = None


@dataclass(frozen=True)
class SerialChain:
    """Joints from the base outwards, and the tool frame rigid in the last joint's frame."""

    joints: tuple[Joint, ...]
    tool_offset: Array = field(default_factory=lambda: np.zeros(3))
    tool_rotation: Array = field(default_factory=lambda: np.eye(3))

    @property
    def active(self) -> tuple[int, ...]:
        """Indices (into ``joints``) of the joints that are coordinates."""
        return tuple(i for i, j in enumerate(self.joints) if j.locked_at is None)

    @property
    def dof(self) -> int:
        return len(self.active)

    def full_angles(self, q: Array) -> Array:
        """All joint angles, the locked ones at their lock and the active ones from q."""
        full = np.array([0.0 if j.locked_at is None else j.locked_at for j in self.joints])
        full[list(self.active)] = np.asarray(q, dtype=float)
        return full

    def full_rates(self, qd: Array) -> Array:
        """Joint rates (or accelerations) of all joints: zero at the locked ones."""
        full = np.zeros(len(self.joints))
        full[list(self.active)] = np.asarray(qd, dtype=float)
        return full


_I3 = np.eye(3)
_I3.flags.writeable = False
# Rodrigues' K and K^2 of each axis (a chain has a few; the striker's contact search and the
# controllers evaluate the forward kinematics at every tick): by the axis's bytes.
_AXIS_TERMS: dict[bytes, tuple[Array, Array]] = {}


def _axis_terms(k: Array) -> tuple[Array, Array]:
    key = k.tobytes()
    terms = _AXIS_TERMS.get(key)
    if terms is None:
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        kx2 = kx @ kx
        kx.flags.writeable = kx2.flags.writeable = False
        if len(_AXIS_TERMS) >= 64:
            _AXIS_TERMS.clear()
        terms = _AXIS_TERMS[key] = (kx, kx2)
    return terms


def axis_rotation(axis: Array, angle: float) -> Array:
    """Rodrigues: the rotation by ``angle`` about the unit vector ``axis``,
    I + sin(angle) K + (1 - cos(angle)) K^2 with K = [axis]_x."""
    kx, kx2 = _axis_terms(np.asarray(axis, dtype=float))
    return _I3 + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx2


def joint_frames(chain: SerialChain, q: Array) -> list[tuple[Array, Array]]:
    """World (rotation, origin) of every joint frame F_1..F_n, locked joints included."""
    r, p = np.eye(3), np.zeros(3)
    frames = []
    for joint, angle in zip(chain.joints, chain.full_angles(q)):
        p = p + r @ joint.offset
        r = r @ axis_rotation(joint.axis, angle)
        frames.append((r, p))
    return frames


def tool_frame(chain: SerialChain, q: Array) -> tuple[Array, Array]:
    """World (rotation, origin) of the tool frame."""
    r, p = joint_frames(chain, q)[-1]
    return r @ chain.tool_rotation, p + r @ chain.tool_offset


def geometric_jacobian(chain: SerialChain, q: Array, point: Array) -> Array:
    """6 x dof Jacobian of the chain's last link at world ``point``: [v; omega] = J qd.

    Column of active joint i: [z_i x (point - o_i); z_i] (revolute joints, world axes z_i).
    """
    frames = joint_frames(chain, q)
    cols = []
    for i in chain.active:
        r, o = frames[i]
        z = r @ chain.joints[i].axis
        cols.append(np.concatenate([np.cross(z, point - o), z]))
    return np.column_stack(cols)


__all__ = [
    'Joint',
    'RigidBody',
    'SerialChain',
    'axis_rotation',
    'geometric_jacobian',
    'joint_frames',
    'tool_frame',
]
