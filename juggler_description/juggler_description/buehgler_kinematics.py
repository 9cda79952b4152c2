"""Kinematics of the Buehgler arm and its paddle (Rizzi & Koditschek 1992, eqs. 4-7).

Conventions (the datasheet header, ``config/buehgler_arm.yaml``):

    H(q) = Rz(q1) . Trans(0, d2, 0) . Ry(q2) . Rz(q3)        gripper frame in the world (base) frame
    n(q)     = H(q) [1 0 0 0]^T                              paddle normal   = gripper x axis
    p(q, s2) = H(q) [dg 0 s2 1]^T                            paddle point (s1 = 0), major axis =
    gripper z

This reproduces eq. (5) of the paper term by term (checked in the tests). No ROS imports here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import yaml

from juggler_description.serial_chain import Joint, RigidBody, SerialChain

Array = np.ndarray

DATASHEET_PATH = Path(__file__).resolve().parent / 'config' / 'buehgler_arm.yaml'


@dataclass(frozen=True)
class BuehglerGeometry:
    """Paddle and shoulder geometry (m). See the datasheet for the meaning of each number."""

    d2: float = 0.12
    dg: float = 0.05
    paddle_s2_min: float = 0.25
    paddle_s2_max: float = 0.65
    paddle_width: float = 0.20
    paddle_thickness: float = 0.01


@dataclass(frozen=True)
class LinkInertia:
    """One rigid link: mass (kg), centre of mass and principal inertia about it, both in the link
    frame."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]


@dataclass(frozen=True)
class JointLimits:
    """Joint names, position range (rad), torque limits (N m), viscous damping (N m s / rad) and
    Coulomb friction (N m; optional ``coulomb`` in the datasheet, written by identification)."""

    names: tuple[str, str, str]
    position_min: tuple[float, float, float]
    position_max: tuple[float, float, float]
    torque_max: tuple[float, float, float]
    damping: tuple[float, float, float]
    coulomb: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ArmDatasheet:
    """Everything the controller knows about the arm, as read from ``buehgler_arm.yaml``."""

    geometry: BuehglerGeometry
    links: tuple[LinkInertia, LinkInertia, LinkInertia]
    joints: JointLimits


def _triple(values: list[float]) -> tuple[float, float, float]:
    if len(values) != 3:
        raise ValueError(f'expected 3 values, got {values!r}')
    return (float(values[0]), float(values[1]), float(values[2]))


def load_arm_datasheet(path: str | Path | None = None) -> ArmDatasheet:
    """Read the arm datasheet YAML (default: this package's ``config/buehgler_arm.yaml``)."""
    path = DATASHEET_PATH if path is None else Path(path)
    with open(path, encoding='utf-8') as f:
        raw = yaml.safe_load(f)
    g = raw['geometry']
    geometry = BuehglerGeometry(**{k: float(g[k]) for k in BuehglerGeometry.__dataclass_fields__})
    links = tuple(
        LinkInertia(
            mass=float(raw['links'][name]['mass']),
            com=_triple(raw['links'][name]['com']),
            inertia=_triple(raw['links'][name]['inertia']),
        )
        for name in ('link1', 'link2', 'link3')
    )
    j = raw['joints']
    joints = JointLimits(
        names=tuple(str(n) for n in j['names']),
        position_min=_triple(j['position_min']),
        position_max=_triple(j['position_max']),
        torque_max=_triple(j['torque_max']),
        damping=_triple(j['damping']),
        coulomb=_triple(j.get('coulomb', [0.0, 0.0, 0.0])),
    )
    return ArmDatasheet(geometry=geometry, links=links, joints=joints)  # type: ignore[arg-type]


@lru_cache(maxsize=1)
def default_datasheet() -> ArmDatasheet:
    """The package datasheet, read once."""
    return load_arm_datasheet()


def buehgler_chain(datasheet: ArmDatasheet | None = None) -> SerialChain:
    """The arm as a serial chain: Rz(q1) . Trans(0, d2, 0) Ry(q2) . Rz(q3), tool = gripper frame.

    The same frames as eq. (5) (tool_frame(chain, q) is H(q), checked in the tests), with each
    link's mass, centre of mass and principal inertia from the datasheet.
    """
    ds = default_datasheet() if datasheet is None else datasheet
    links = [RigidBody(link.mass, np.array(link.com), np.diag(link.inertia)) for link in ds.links]
    z, y = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    names = ds.joints.names
    return SerialChain((Joint(names[0], np.zeros(3), z, links[0]),
                        Joint(names[1], np.array([0.0, ds.geometry.d2, 0.0]), y, links[1]),
                        Joint(names[2], np.zeros(3), z, links[2])))


def _geom(geom: BuehglerGeometry | None) -> BuehglerGeometry:
    return default_datasheet().geometry if geom is None else geom


def cross3(a: Array, b: Array) -> Array:
    """a x b for 3-vectors, written out: np.cross's generality costs far more than the
    arithmetic."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def rotation(q: Array) -> Array:
    """Rotation part of H(q): Rz(q1) Ry(q2) Rz(q3) (columns: paddle normal, paddle width, major
    axis)."""
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    c3, s3 = math.cos(q[2]), math.sin(q[2])
    return np.array(
        [
            [c1 * c2 * c3 - s1 * s3, -c1 * c2 * s3 - s1 * c3, c1 * s2],
            [s1 * c2 * c3 + c1 * s3, -s1 * c2 * s3 + c1 * c3, s1 * s2],
            [-s2 * c3, s2 * s3, c2],
        ]
    )


def shoulder_origin(q: Array, geom: BuehglerGeometry | None = None) -> Array:
    """Origin of the gripper frame (on the joint-2 axis): Rz(q1) (0, d2, 0)."""
    d2 = _geom(geom).d2
    return np.array([-math.sin(q[0]) * d2, math.cos(q[0]) * d2, 0.0])


def gripper_frame(q: Array, geom: BuehglerGeometry | None = None) -> Array:
    """Homogeneous gripper frame H(q) = Rz(q1) Trans(0, d2, 0) Ry(q2) Rz(q3), 4x4 (used in eq.
    4)."""
    h = np.eye(4)
    h[:3, :3] = rotation(q)
    h[:3, 3] = shoulder_origin(q, geom)
    return h


def paddle_normal(q: Array) -> Array:
    """World paddle normal n(q) of eq. (5): the gripper x axis (independent of s and of d2, dg)."""
    return rotation(q)[:, 0]


def paddle_point(q: Array, s2: float, geom: BuehglerGeometry | None = None) -> Array:
    """World paddle-surface point p(q, s2) of eq. (5): origin + dg * x + s2 * z (s1 = 0)."""
    g = _geom(geom)
    r = rotation(q)
    return shoulder_origin(q, g) + g.dg * r[:, 0] + s2 * r[:, 2]


def _wrap(angle: float) -> float:
    """Angle wrapped into [-pi, pi] (IEEE remainder: exact, no loss of precision)."""
    return math.remainder(angle, 2.0 * math.pi)


def inverse_kinematics(
    b: Array, q3: float = 0.0, geom: BuehglerGeometry | None = None
) -> tuple[float, float, float]:
    """Inverse paddle kinematics p^{-1}(b) of eq. (6): (q1, q2, s2) with p((q1, q2, q3), s2) = b.

    Re-derived from eq. (5) (the printed eq. 6 is garbled). Rotating the world by -q1, eq. (5) reads

        Rz(-q1) b = (u, d2 + dg sin q3, z) with
        u = dg cos q3 cos q2 + s2 sin q2,   z = -dg cos q3 sin q2 + s2 cos q2.

    The lateral offset e = d2 + dg sin q3 is fixed by q3, so the horizontal radius r gives
    u = -sqrt(r^2 - e^2) (the branch with sin q2 < 0, the only one inside the joint-2 range
    [-2.8, -0.3]: the paddle reaches out along the rotated -x axis), and q1 = atan2(b_y, b_x) -
    atan2(e, u). (u, z) is (a, s2) with a = dg cos q3 rotated by -q2, hence s2 = sqrt(u^2 + z^2 -
    a^2) >= 0 and q2 = atan2(s2, a) - atan2(z, u), wrapped into (-pi, pi].

    Raises ValueError when b is out of reach for this q3 (r < |e| or |b - shoulder| < |a|).
    """
    g = _geom(geom)
    bx, by, bz = float(b[0]), float(b[1]), float(b[2])
    e = g.d2 + g.dg * math.sin(q3)
    a = g.dg * math.cos(q3)
    u2 = bx * bx + by * by - e * e
    if u2 < 0.0:
        raise ValueError(
            f"point {b} is inside the cylinder of radius {abs(e):.3f} m the paddle cannot reach"
        )
    u = -math.sqrt(u2)
    s2sq = u2 + bz * bz - a * a
    if s2sq < 0.0:
        raise ValueError(
            f"point {b} is closer to the shoulder than the paddle offset {abs(a):.3f} m"
        )
    s2 = math.sqrt(s2sq)
    q1 = _wrap(math.atan2(by, bx) - math.atan2(e, u))
    q2 = _wrap(math.atan2(s2, a) - math.atan2(bz, u))
    return q1, q2, s2


def joint_axes(q: Array, geom: BuehglerGeometry | None = None) -> tuple[Array, Array]:
    """World joint axes (3x3, columns z1, y2, z3) and a point on each axis (3x3, columns)."""
    r = rotation(q)
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    axes = np.column_stack([[0.0, 0.0, 1.0], [-s1, c1, 0.0], r[:, 2]])
    o = shoulder_origin(q, geom)
    points = np.column_stack([np.zeros(3), o, o])
    return axes, points


def point_jacobian(q: Array, point: Array, geom: BuehglerGeometry | None = None) -> Array:
    """3x3 Jacobian of the velocity of the paddle-fixed point now at world ``point``: v = J qd.

    Column i is axis_i x (point - point on axis_i) (all three joints are revolute).
    """
    axes, points = joint_axes(q, geom)
    return np.column_stack([cross3(axes[:, i], point - points[:, i]) for i in range(3)])


def hit_point_jacobian(q: Array, s2: float, geom: BuehglerGeometry | None = None) -> Array:
    """Hit-point velocity Jacobian D_q p(q, s) of eq. (7): v = J(q, s2) qd with s held fixed.

    Holding s fixed is the projection Pi_Q of eq. (7): the paddle point's velocity due to the
    robot's motion only, not the contact point sliding over the paddle with the ball.
    """
    return point_jacobian(q, paddle_point(q, s2, geom), geom)


__all__ = [
    'ArmDatasheet',
    'BuehglerGeometry',
    'buehgler_chain',
    'cross3',
    'JointLimits',
    'LinkInertia',
    'default_datasheet',
    'gripper_frame',
    'hit_point_jacobian',
    'inverse_kinematics',
    'joint_axes',
    'load_arm_datasheet',
    'paddle_normal',
    'paddle_point',
    'point_jacobian',
    'rotation',
    'shoulder_origin',
]
