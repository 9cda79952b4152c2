"""The control-rate inputs read from their CDR bytes (``raw=True`` subscriptions), no message built.

Why: taking a message makes rclpy build it in Python (each nested default through its generated
``__init__``), and a node woken for one message at a time pays for that code cold: per message
woken every 2 ms, a reader's CPU was 270-360 us taking JointState, JointReference and
BallStateArray messages and 175-195 us taking the same bytes raw (``scripts/message_cost.py``,
docs/results.md issue 11). The torque loop's two nodes take one such message every tick each.

A view has the attributes the nodes and :mod:`juggler_interfaces.conversions` read
(``header.stamp.sec``/``nanosec``, ``header.frame_id``, ``name``, the float64[] fields as tuples,
``source_exposure``), decoded from the bytes exactly as rclpy would (the same CDR rules as the
writer: little or big endian from the encapsulation header, alignment from the body's start), so
a raw subscriber sees the values a typed one would (``tests/test_cdr_views.py``). Bytes that do
not decode (truncated, a count past the end) raise ``ValueError``, as a bad message does.
"""

from __future__ import annotations

import struct
from typing import Any

_HEADER_BYTES = 4      # CDR encapsulation: 2 bytes representation id, 2 bytes options


class Stamp:
    __slots__ = ('sec', 'nanosec')

    def __init__(self, sec: int, nanosec: int) -> None:
        self.sec, self.nanosec = sec, nanosec


class Header:
    __slots__ = ('stamp', 'frame_id')

    def __init__(self, stamp: Stamp, frame_id: str) -> None:
        self.stamp, self.frame_id = stamp, frame_id


_LE = (struct.Struct('<I').unpack_from, struct.Struct('<iII').unpack_from,
       struct.Struct('<iI').unpack_from, struct.Struct('<i').unpack_from, '<')
_BE = (struct.Struct('>I').unpack_from, struct.Struct('>iII').unpack_from,
       struct.Struct('>iI').unpack_from, struct.Struct('>i').unpack_from, '>')


class CdrReader:
    """Sequential CDR (XCDR1, as Fast DDS writes ROS 2 messages) reader of one buffer.

    Alignment is relative to the body (after the 4-byte encapsulation header); an empty
    float64[] has no padding after its count (as Fast CDR writes it). Public: other views of
    raw messages (juggler_vision.camera_views) read with it."""

    __slots__ = ('buf', 'pos', 'end', 'u32', 'head', 'stamp', 'i32', 'order')

    def __init__(self, data: bytes) -> None:
        if len(data) < _HEADER_BYTES + 12 or data[1] not in (0, 1):
            raise ValueError(f'not a CDR message ({len(data)} bytes)')
        self.u32, self.head, self.stamp, self.i32, self.order = \
            _LE if data[1] == 1 else _BE     # CDR_LE / CDR_BE
        self.buf = data
        self.pos = _HEADER_BYTES
        self.end = len(data)

    def _take(self, n: int) -> int:
        """Start of the next ``n`` bytes, 4-aligned (every field here starts 4-aligned)."""
        at = self.pos + (-self.pos % 4)       # the body starts at 4: same alignment
        if at + n > self.end:
            raise ValueError(f'CDR message ends at byte {self.end}, field needs {at + n}')
        self.pos = at + n
        return at

    def uint32(self) -> int:
        return self.u32(self.buf, self._take(4))[0]

    def string(self) -> str:
        n = self.uint32()              # length with the terminating NUL
        at = self._take(n)
        return self.buf[at:at + n - 1].decode() if n > 1 else ''

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.uint32())]

    def float64s(self) -> tuple[float, ...]:
        n = self.uint32()
        if n == 0:
            return ()
        if (self.pos - _HEADER_BYTES) % 8:
            self.pos += 4                     # 8-aligned in the body
        return struct.unpack_from(f'{self.order}{n}d', self.buf, self._take(8 * n))

    def doubles(self, n: int) -> tuple[float, ...]:
        """A fixed-size float64[n] (no count), 8-aligned in the body."""
        if (self.pos - _HEADER_BYTES) % 8:
            self.pos += -(self.pos - _HEADER_BYTES) % 8
        at = self.pos
        if at + 8 * n > self.end:
            raise ValueError(f'CDR message ends at byte {self.end}, field needs {at + 8 * n}')
        self.pos = at + 8 * n
        return struct.unpack_from(f'{self.order}{n}d', self.buf, at)

    def int32(self) -> int:
        return self.i32(self.buf, self._take(4))[0]

    def uint8(self) -> int:
        at = self.pos
        if at + 1 > self.end:
            raise ValueError(f'CDR message ends at byte {self.end}, field needs {at + 1}')
        self.pos = at + 1
        return self.buf[at]

    def time(self) -> Stamp:
        return Stamp(*self.stamp(self.buf, self._take(8)))

    def header(self) -> Header:
        # stamp.sec, stamp.nanosec and frame_id's length: 12 bytes, read at once
        sec, nanosec, n = self.head(self.buf, self._take(12))
        at = self._take(n)
        return Header(Stamp(sec, nanosec), self.buf[at:at + n - 1].decode() if n > 1 else '')


class JointStateView:
    """``sensor_msgs/JointState`` as :func:`conversions.joint_state_from_msg` reads it."""

    __slots__ = ('header', 'name', 'position', 'velocity', 'effort')

    def __init__(self, data: bytes) -> None:
        r = CdrReader(data)
        self.header = r.header()
        self.name = r.strings()
        self.position = r.float64s()
        self.velocity = r.float64s()
        self.effort = r.float64s()


class JointTorqueCommandView:
    """``juggler_msgs/JointTorqueCommand`` as :func:`conversions.efforts_from_msg` reads it."""

    __slots__ = ('header', 'name', 'effort', 'source_exposure')

    def __init__(self, data: bytes) -> None:
        r = CdrReader(data)
        self.header = r.header()
        self.name = r.strings()
        self.effort = r.float64s()
        self.source_exposure = r.time()


class JointReferenceView:
    """``juggler_msgs/JointReference`` as :func:`conversions.reference_from_msg` reads it (from
    its bytes, or from a reader inside a :class:`JointReferenceTrajectoryView`)."""

    __slots__ = ('header', 'name', 'position', 'velocity', 'acceleration', 'source_exposure')

    def __init__(self, data: bytes | CdrReader) -> None:
        r = data if isinstance(data, CdrReader) else CdrReader(data)
        self.header = r.header()
        self.name = r.strings()
        self.position = r.float64s()
        self.velocity = r.float64s()
        self.acceleration = r.float64s()
        self.source_exposure = r.time()


class Vector:
    """A ``geometry_msgs/Point`` or ``Vector3``."""

    __slots__ = ('x', 'y', 'z')

    def __init__(self, x: float, y: float, z: float) -> None:
        self.x, self.y, self.z = x, y, z


class BallStateView:
    __slots__ = ('id', 'position', 'velocity', 'covariance', 'status', 'last_measurement')


class BallStateArrayView:
    """``juggler_msgs/BallStateArray`` as :func:`conversions.balls_from_msg` reads it (from its
    bytes, or from a reader inside a :class:`BallStateTrajectoryView`)."""

    __slots__ = ('header', 'balls')

    def __init__(self, data: bytes | CdrReader) -> None:
        r = data if isinstance(data, CdrReader) else CdrReader(data)
        self.header = r.header()
        self.balls = []
        for _ in range(r.uint32()):
            s = BallStateView()
            s.id = r.int32()
            p = r.doubles(6)                  # position (Point), velocity (Vector3)
            s.position, s.velocity = Vector(*p[:3]), Vector(*p[3:])
            s.covariance = r.doubles(36)
            s.status = r.uint8()
            s.last_measurement = r.time()
            self.balls.append(s)


class BallStateTrajectoryView:
    """``juggler_msgs/BallStateTrajectory``: ``states``, a :class:`BallStateArrayView` a tick."""

    __slots__ = ('header', 'states')

    def __init__(self, data: bytes) -> None:
        r = CdrReader(data)
        self.header = r.header()
        self.states = [BallStateArrayView(r) for _ in range(r.uint32())]


class JointReferenceTrajectoryView:
    """``juggler_msgs/JointReferenceTrajectory``: ``points``, a :class:`JointReferenceView` a
    tick."""

    __slots__ = ('header', 'points')

    def __init__(self, data: bytes) -> None:
        r = CdrReader(data)
        self.header = r.header()
        self.points = [JointReferenceView(r) for _ in range(r.uint32())]


#: the views of the message types read raw, by type (see :func:`take_views`)
VIEWS: dict[type, type] = {}


def _register() -> None:
    from sensor_msgs.msg import JointState

    from juggler_msgs.msg import (
        BallStateArray,
        BallStateTrajectory,
        JointReference,
        JointReferenceTrajectory,
        JointTorqueCommand,
    )
    VIEWS.update({JointState: JointStateView, JointTorqueCommand: JointTorqueCommandView,
                  JointReference: JointReferenceView, BallStateArray: BallStateArrayView,
                  BallStateTrajectory: BallStateTrajectoryView,
                  JointReferenceTrajectory: JointReferenceTrajectoryView})


_register()


def view_or_reject(view: type, data: bytes, diag: Any, reason: str) -> Any:
    """``view(data)``, or None after counting the bytes as rejected input ``reason`` on ``diag``
    (a NodeDiagnostics), as a node counts any bad message."""
    try:
        return view(data)
    except ValueError as exc:
        diag.reject(reason, f'undecodable {view.__name__[:-4]}: {exc}')
        return None
