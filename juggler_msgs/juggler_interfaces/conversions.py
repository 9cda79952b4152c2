"""Message <-> numpy conversions, in one place for every node.

Validation lives here too: a message that does not fit raises ``ValueError`` naming what was
wrong and what was expected, so a node can log it, count it and keep running.

Why the builders fill default-constructed messages field by field instead of passing nested
messages as keyword arguments: a generated message's ``__init__`` builds every default
(``kwargs.get('stamp', Time())`` evaluates ``Time()`` anyway), so ``Header(stamp=Time(...))``
builds two Time objects and ``BallState(position=Point(...), ...)`` two of each nested message.
These run several times per control tick in every node (500 Hz), and filling the defaults
halves the objects built. Joint vectors are checked with scalar ``math.isfinite`` and taken
as they come when the names are already in the expected order (the usual case), rather than
through numpy reductions over 3 elements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Vector3
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from juggler_interfaces.stamps import NS_PER_S, from_ns, to_ns
from juggler_interfaces.topics import WORLD_FRAME
from juggler_msgs.msg import (
    BallMeasurement,
    BallMeasurementArray,
    BallState,
    BallStateArray,
    BallStateTrajectory,
    JointReference,
    JointReferenceTrajectory,
    JointTorqueCommand,
)


@dataclass
class Ball:
    """One ball's state as numpy arrays (world frame, SI units)."""

    id: int
    position: np.ndarray
    velocity: np.ndarray
    covariance: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    status: int = BallState.STATUS_TRACKING
    last_measurement_ns: int = 0


def set_stamp(stamp: Time, ns: int) -> None:
    """Write ``ns`` (>= 0) into an existing ``builtin_interfaces/Time`` (see the module doc)."""
    if ns < 0:
        raise ValueError(f'stamp must be >= 0 ns, got {ns}')
    stamp.sec, stamp.nanosec = divmod(ns, NS_PER_S)


def header(stamp_ns: int, frame_id: str = WORLD_FRAME) -> Header:
    h = Header(frame_id=frame_id)
    set_stamp(h.stamp, stamp_ns)
    return h


def set_xyz(msg: Point | Vector3, v: Sequence[float]) -> None:
    """Write a 3-vector into an existing Point or Vector3."""
    msg.x, msg.y, msg.z = float(v[0]), float(v[1]), float(v[2])


def point(v: Sequence[float]) -> Point:
    return Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def vector3(v: Sequence[float]) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def xyz(p: Point | Vector3) -> np.ndarray:
    return np.array([p.x, p.y, p.z])


def ball_state_array(stamp_ns: int, balls: Sequence[Ball]) -> BallStateArray:
    msg = BallStateArray()
    msg.header.frame_id = WORLD_FRAME
    set_stamp(msg.header.stamp, stamp_ns)
    for b in balls:
        msg.balls.append(fill_ball_state(BallState(), b))
    return msg


def ball_state_trajectory(ticks: Sequence[tuple[int, Sequence[Ball]]]) -> BallStateTrajectory:
    """The states of consecutive ticks, ``ticks`` = [(stamp_ns, balls), ...] (at least one)."""
    if not ticks:
        raise ValueError('a ball state trajectory needs at least one tick')
    msg = BallStateTrajectory()
    msg.header.frame_id = WORLD_FRAME
    set_stamp(msg.header.stamp, ticks[0][0])
    msg.states = [ball_state_array(stamp, balls) for stamp, balls in ticks]
    return msg


def fill_ball_state(s: BallState, b: Ball) -> BallState:
    """Write ``b`` into the message ``s`` (a new one, or one kept to be refilled)."""
    s.id, s.status = int(b.id), int(b.status)
    set_xyz(s.position, b.position)
    set_xyz(s.velocity, b.velocity)
    s.covariance = np.asarray(b.covariance, dtype=float).reshape(36)
    set_stamp(s.last_measurement, int(b.last_measurement_ns))
    return s


def balls_from_msg(msg: BallStateArray) -> list[Ball]:
    balls = []
    for s in msg.balls:
        p, v = xyz(s.position), xyz(s.velocity)
        if not all(map(math.isfinite, (*p, *v))):
            raise ValueError(f'ball {s.id}: position/velocity must be finite, got {p}, {v}')
        balls.append(Ball(s.id, p, v, np.asarray(s.covariance, dtype=float).reshape(6, 6),
                          s.status, to_ns(s.last_measurement)))
    return balls


def _named_vector(names: Sequence[str], values: Sequence[float], what: str,
                  expected_names: Sequence[str], extra_ok: bool = False) -> np.ndarray:
    """Reorder ``values`` by ``names`` into the order of ``expected_names``, validating both.

    ``extra_ok``: names beyond the expected ones are ignored (a joint state: a driver, as
    joint_state_broadcaster does, may publish every joint it has, a gripper's say), else
    refused (a command must name exactly the arm's joints)."""
    names = list(names)
    if len(values) == len(names) and names == list(expected_names):
        # Already in order (every node of ours sends its joints in datasheet order).
        if all(map(math.isfinite, values)):
            return np.array(values, dtype=float)
        raise ValueError(f'{what}: values must be finite, got {[float(v) for v in values]}')
    if len(values) != len(names):
        raise ValueError(f'{what}: {len(values)} values for {len(names)} joint names '
                         f'(expected one value per name)')
    unknown = sorted(set(names) - set(expected_names))
    if unknown and not extra_ok:
        raise ValueError(f'{what}: unknown joint names {unknown}, expected {list(expected_names)}')
    missing = sorted(set(expected_names) - set(names))
    if missing:
        raise ValueError(f'{what}: missing joints {missing}, expected {list(expected_names)}')
    out = np.array([values[names.index(n)] for n in expected_names], dtype=float)
    if not np.all(np.isfinite(out)):
        raise ValueError(f'{what}: values must be finite, got {out.tolist()}')
    return out


def torque_command(stamp_ns: int, names: Sequence[str], effort: Sequence[float],
                   source_exposure_ns: int = 0) -> JointTorqueCommand:
    msg = JointTorqueCommand(name=list(names), effort=[float(e) for e in effort])
    set_stamp(msg.header.stamp, stamp_ns)
    set_stamp(msg.source_exposure, int(source_exposure_ns))
    return msg


def efforts_from_msg(msg: JointTorqueCommand, joint_names: Sequence[str]) -> np.ndarray:
    return _named_vector(msg.name, msg.effort, 'joint_torque_cmd.effort', joint_names)


def joint_state(stamp_ns: int, names: Sequence[str], q: Sequence[float], qd: Sequence[float],
                effort: Sequence[float]) -> JointState:
    msg = JointState(name=list(names), position=[float(x) for x in q],
                     velocity=[float(x) for x in qd], effort=[float(x) for x in effort])
    set_stamp(msg.header.stamp, stamp_ns)
    return msg


def joint_positions_from_msg(msg: JointState, joint_names: Sequence[str]) -> np.ndarray:
    """The positions of ``joint_names``, in that order (ValueError naming what is wrong)."""
    return _named_vector(msg.name, msg.position, 'joint_states.position', joint_names, True)


def joint_state_from_msg(msg: JointState, joint_names: Sequence[str]
                         ) -> tuple[np.ndarray, np.ndarray]:
    q = joint_positions_from_msg(msg, joint_names)
    qd = _named_vector(msg.name, msg.velocity, 'joint_states.velocity', joint_names, True)
    return q, qd


def joint_reference(stamp_ns: int, names: Sequence[str], q: Sequence[float],
                    qd: Sequence[float], qdd: Sequence[float],
                    source_exposure_ns: int = 0) -> JointReference:
    msg = JointReference(name=list(names), position=[float(x) for x in q],
                         velocity=[float(x) for x in qd], acceleration=[float(x) for x in qdd])
    set_stamp(msg.header.stamp, stamp_ns)
    set_stamp(msg.source_exposure, int(source_exposure_ns))
    return msg


def joint_reference_trajectory(points: Sequence[JointReference]) -> JointReferenceTrajectory:
    """The references of consecutive ticks in one message (at least one point)."""
    if not points:
        raise ValueError('a joint reference trajectory needs at least one point')
    msg = JointReferenceTrajectory()
    msg.header.stamp.sec = points[0].header.stamp.sec
    msg.header.stamp.nanosec = points[0].header.stamp.nanosec
    msg.points = list(points)
    return msg


def reference_from_msg(msg: JointReference, joint_names: Sequence[str]
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (_named_vector(msg.name, msg.position, 'joint_reference.position', joint_names),
            _named_vector(msg.name, msg.velocity, 'joint_reference.velocity', joint_names),
            _named_vector(msg.name, msg.acceleration, 'joint_reference.acceleration',
                          joint_names))


@dataclass
class Measurement:
    """One triangulated ball in one stereo frame."""

    position: np.ndarray
    covariance: np.ndarray
    left_uv: tuple[float, float]
    right_uv: tuple[float, float]
    left_area: float = 0.0
    right_area: float = 0.0
    id: int = -1
    #: 3x3 d(position)/d(velocity), s (cameras exposed at different times); None: zero
    velocity_sensitivity: np.ndarray | None = None


def measurement_array(stamp_ns: int, measurements: Sequence[Measurement],
                      frame_dropped: bool = False, left_stamp_ns: int | None = None,
                      right_stamp_ns: int | None = None) -> BallMeasurementArray:
    """The array for one stereo frame; the cameras' own stamps default to ``stamp_ns``."""
    msg = BallMeasurementArray(
        header=header(stamp_ns), frame_dropped=frame_dropped,
        left_stamp=from_ns(stamp_ns if left_stamp_ns is None else left_stamp_ns),
        right_stamp=from_ns(stamp_ns if right_stamp_ns is None else right_stamp_ns))
    for m in measurements:
        sens = (np.zeros(9) if m.velocity_sensitivity is None
                else np.asarray(m.velocity_sensitivity, dtype=float).reshape(9))
        msg.measurements.append(BallMeasurement(
            id=int(m.id), position=point(m.position),
            position_covariance=np.asarray(m.covariance, dtype=float).reshape(9),
            left_u=float(m.left_uv[0]), left_v=float(m.left_uv[1]),
            right_u=float(m.right_uv[0]), right_v=float(m.right_uv[1]),
            left_area=float(m.left_area), right_area=float(m.right_area),
            velocity_sensitivity=sens))
    return msg


def measurements_from_msg(msg: BallMeasurementArray) -> list[Measurement]:
    out = []
    for m in msg.measurements:
        p = xyz(m.position)
        if not all(map(math.isfinite, p)):
            raise ValueError(f'measurement position must be finite, got {p}')
        sens = np.asarray(m.velocity_sensitivity, dtype=float).reshape(3, 3)
        if not np.all(np.isfinite(sens)):
            raise ValueError(
                f"measurement velocity_sensitivity must be finite, got {sens.tolist()}"
            )
        out.append(Measurement(p, np.asarray(m.position_covariance, dtype=float).reshape(3, 3),
                               (m.left_u, m.left_v), (m.right_u, m.right_v),
                               m.left_area, m.right_area, m.id, sens if np.any(sens) else None))
    return out


def pose_matrix(pose: Sequence[float]) -> np.ndarray:
    """4x4 homogeneous transform from [x, y, z, qx, qy, qz, qw] (ROS quaternion order)."""
    if len(pose) != 7:
        raise ValueError(f'a pose needs 7 numbers [x, y, z, qx, qy, qz, qw], got {len(pose)}')
    x, y, z, qx, qy, qz, qw = (float(v) for v in pose)
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f'pose quaternion must be finite and non-zero, got {list(pose[3:])}')
    qx, qy, qz, qw = qx / n, qy / n, qz / n, qw / n
    t = np.eye(4)
    t[:3, :3] = [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
                 [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
                 [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]]
    t[:3, 3] = (x, y, z)
    return t
