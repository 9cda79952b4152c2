"""The burst messages written straight to their CDR bytes, for ``publish(bytes)``.

A ball-state or joint-reference trajectory is a frame's burst, sent on the way from the camera
frame to the torque loop. Refilling the rclpy message (juggler_interfaces.reused_messages) and
letting ``publish`` serialize it costs ~0.2 ms a trajectory in Python setters and the generated
C conversion of every nested message; packing the same fields here costs a fraction of that.
The bytes are those ``rclpy.serialization.serialize_message`` gives for the message the
conversions build (XCDR1 little-endian, padding zero; ``tests/test_cdr_writers.py``), read back
by :mod:`juggler_interfaces.cdr_views` and by any ROS 2 reader.
"""

from __future__ import annotations

import struct
from typing import Sequence

import numpy as np

from juggler_interfaces.conversions import NS_PER_S, WORLD_FRAME, Ball

_ENCAPSULATION = b'\x00\x01\x00\x00'       # CDR_LE, options 0
_U32 = struct.Struct('<I')
_TIME = struct.Struct('<iI')
_BALL_HEAD = struct.Struct('<i')
_XYZ2 = struct.Struct('<6d')
_COV = struct.Struct('<36d')


class CdrWriter:
    """Sequential little-endian CDR writer; alignment is relative to the body (after the
    4-byte encapsulation header), as in :class:`juggler_interfaces.cdr_views.CdrReader`."""

    __slots__ = ('buf',)

    def __init__(self) -> None:
        self.buf = bytearray(_ENCAPSULATION)

    def _align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += bytes(pad)

    def uint32(self, value: int) -> None:
        self._align(4)
        self.buf += _U32.pack(value)

    def string(self, text: str) -> None:
        data = text.encode()
        self.uint32(len(data) + 1)
        self.buf += data + b'\x00'

    def strings(self, texts: Sequence[str]) -> None:
        self.uint32(len(texts))
        for text in texts:
            self.string(text)

    def time(self, ns: int) -> None:
        if ns < 0:
            raise ValueError(f'stamp must be >= 0 ns, got {ns}')
        self._align(4)
        self.buf += _TIME.pack(*divmod(int(ns), NS_PER_S))

    def header(self, stamp_ns: int, frame_id: str) -> None:
        self.time(stamp_ns)
        self.string(frame_id)

    def getvalue(self) -> bytes:
        """The message's bytes so far."""
        return bytes(self.buf)


def _ball_state(w: CdrWriter, b: Ball) -> None:
    cov = np.asarray(b.covariance, dtype=float).reshape(36)   # ValueError unless 36 values
    w._align(4)
    w.buf += _BALL_HEAD.pack(int(b.id))
    w._align(8)
    p, v = b.position, b.velocity
    w.buf += _XYZ2.pack(float(p[0]), float(p[1]), float(p[2]),
                        float(v[0]), float(v[1]), float(v[2]))
    w.buf += _COV.pack(*cov.tolist())
    w.buf.append(int(b.status))
    w.time(int(b.last_measurement_ns))


def ball_state_trajectory_bytes(ticks: Sequence[tuple[int, Sequence[Ball]]]) -> bytes:
    """``juggler_msgs/BallStateTrajectory`` of ``ticks`` = [(stamp_ns, balls), ...] (at least
    one), as :func:`conversions.ball_state_trajectory` of the ticks' ``ball_state_array``s:
    the header stamped with the first tick, every frame id ``world``."""
    if not ticks:
        raise ValueError('a ball state trajectory needs at least one tick')
    w = CdrWriter()
    w.header(ticks[0][0], WORLD_FRAME)
    w.uint32(len(ticks))
    for stamp, balls in ticks:
        w.header(stamp, WORLD_FRAME)
        w.uint32(len(balls))
        for b in balls:
            _ball_state(w, b)
    return w.getvalue()


class JointReferenceTrajectoryWriter:
    """``juggler_msgs/JointReferenceTrajectory`` of fixed joint ``names`` as CDR bytes, as
    :func:`conversions.joint_reference_trajectory` of the points' ``joint_reference``s (the
    names' bytes are written once: a string[] starting 4-aligned is the same bytes anywhere)."""

    def __init__(self, names: Sequence[str]) -> None:
        w = CdrWriter()
        w.strings(list(names))
        self._names = bytes(w.buf[len(_ENCAPSULATION):])
        self._n = len(names)
        self._values = struct.Struct(f'<{self._n}d')
        self._count = _U32.pack(self._n)

    def _array(self, w: CdrWriter, values) -> None:
        w.buf += self._count
        if self._n:
            w._align(8)
            w.buf += self._values.pack(*values)

    def __call__(self, points: Sequence[tuple[int, np.ndarray, np.ndarray, np.ndarray, int]]
                 ) -> bytes:
        """``points`` = [(stamp_ns, q, qd, qdd, source_exposure_ns), ...], at least one; each
        of q, qd, qdd with one value per joint."""
        if not points:
            raise ValueError('a joint reference trajectory needs at least one point')
        w = CdrWriter()
        w.header(points[0][0], '')
        w.uint32(len(points))
        for stamp, q, qd, qdd, exposure in points:
            w.header(stamp, '')
            w._align(4)
            w.buf += self._names
            for values in (q, qd, qdd):
                if len(values) != self._n:
                    raise ValueError(f'{len(values)} values for {self._n} joints')
                w._align(4)
                # numpy's tolist gives Python floats at once (element by element is ~10x slower)
                self._array(w, values.tolist() if isinstance(values, np.ndarray) else values)
            w.time(int(exposure))
        return w.getvalue()
