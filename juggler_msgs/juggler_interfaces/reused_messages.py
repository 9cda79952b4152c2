"""Messages a node sends at the control rate, built once and refilled for each send.

Why: a generated message's ``__init__`` builds every nested default (a Header builds a Time, a
BallState a Point, a Vector3 and a Time, each importing its class on every call), so building a
JointState costs ~12 us and a one-ball BallStateArray ~18 us here, against ~2-3 us to write the
same content into a message that exists (``scripts/message_cost.py``, docs/results.md issue 11).
The simulator and the controller each send one or more of these every control tick (the observer's
and the laws' bursts are written as CDR bytes: :mod:`juggler_interfaces.cdr_writers`). ``publish``
serializes the message before it returns, so refilling it for the next send is safe; a caller that
keeps a message beyond that (to send it again later) must keep one built by
:mod:`juggler_interfaces.conversions` instead.

Each ``fill`` writes exactly the fields :mod:`juggler_interfaces.conversions` builds from the
same arguments, so the serialized bytes are the same (``juggler_msgs/test``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from sensor_msgs.msg import JointState

from juggler_interfaces.conversions import Ball, fill_ball_state, set_stamp
from juggler_interfaces.topics import WORLD_FRAME
from juggler_msgs.msg import (
    BallState,
    BallStateArray,
    JointReference,
    JointTorqueCommand,
)


class JointStateOut:
    """A ``sensor_msgs/JointState`` of fixed joint names (:func:`conversions.joint_state`)."""

    def __init__(self, names: Sequence[str]) -> None:
        self.msg = JointState(name=list(names))

    def fill(self, stamp_ns: int, q: np.ndarray, qd: np.ndarray, effort: np.ndarray
             ) -> JointState:
        m = self.msg
        set_stamp(m.header.stamp, stamp_ns)
        # float64[] fields are array.array('d'): a list of floats converts fastest
        m.position = np.asarray(q, dtype=float).tolist()
        m.velocity = np.asarray(qd, dtype=float).tolist()
        m.effort = np.asarray(effort, dtype=float).tolist()
        return m


class TorqueCommandOut:
    """A ``JointTorqueCommand`` of fixed joint names and commander id
    (:func:`conversions.torque_command` with ``header.frame_id`` set)."""

    def __init__(self, names: Sequence[str], frame_id: str = '') -> None:
        self.msg = JointTorqueCommand(name=list(names))
        self.msg.header.frame_id = frame_id

    def fill(self, stamp_ns: int, effort: np.ndarray, source_exposure_ns: int = 0
             ) -> JointTorqueCommand:
        m = self.msg
        set_stamp(m.header.stamp, stamp_ns)
        set_stamp(m.source_exposure, int(source_exposure_ns))
        m.effort = np.asarray(effort, dtype=float).tolist()
        return m


class JointReferenceOut:
    """A ``JointReference`` of fixed joint names (:func:`conversions.joint_reference`)."""

    def __init__(self, names: Sequence[str]) -> None:
        self.msg = JointReference(name=list(names))

    def fill(self, stamp_ns: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
             source_exposure_ns: int = 0) -> JointReference:
        m = self.msg
        set_stamp(m.header.stamp, stamp_ns)
        set_stamp(m.source_exposure, int(source_exposure_ns))
        m.position = np.asarray(q, dtype=float).tolist()
        m.velocity = np.asarray(qd, dtype=float).tolist()
        m.acceleration = np.asarray(qdd, dtype=float).tolist()
        return m


class BallStateArrayOut:
    """A ``BallStateArray`` in the world frame (:func:`conversions.ball_state_array`); one
    ``BallState`` kept per ball slot, so a slot's message is built once."""

    def __init__(self) -> None:
        self.msg = BallStateArray()
        self.msg.header.frame_id = WORLD_FRAME
        self._states: list[BallState] = []

    def fill(self, stamp_ns: int, balls: Sequence[Ball]) -> BallStateArray:
        m = self.msg
        set_stamp(m.header.stamp, stamp_ns)
        while len(self._states) < len(balls):
            self._states.append(BallState())
        out = self._states[:len(balls)]
        for s, b in zip(out, balls):
            fill_ball_state(s, b)
        m.balls = out
        return m


class BallTruthOut:
    """A simulator's ground truth ``BallStateArray``: ids, positions and velocities only, the
    rest as :func:`conversions.ball_state_array` leaves a :class:`Ball` of default fields (zero
    covariance, tracking, no measurement), written once per slot."""

    def __init__(self) -> None:
        self.msg = BallStateArray()
        self.msg.header.frame_id = WORLD_FRAME
        self._states: dict[int, BallState] = {}

    def fill(self, stamp_ns: int, ids: Sequence[int], positions: np.ndarray,
             velocities: np.ndarray) -> BallStateArray:
        """Balls ``ids`` with rows ``positions[k]``, ``velocities[k]`` (k-th id)."""
        m = self.msg
        set_stamp(m.header.stamp, stamp_ns)
        out = []
        for ball_id, p, v in zip(ids, np.asarray(positions, dtype=float).tolist(),
                                 np.asarray(velocities, dtype=float).tolist()):
            s = self._states.get(ball_id)
            if s is None:
                s = self._states[ball_id] = BallState(id=int(ball_id))
            s.position.x, s.position.y, s.position.z = p
            s.velocity.x, s.velocity.y, s.velocity.z = v
            out.append(s)
        m.balls = out
        return m
