"""The burst messages written as CDR bytes are the bytes rclpy serializes for the message the
conversions build (but the padding, which Fast CDR leaves as it finds it and this writer zeroes),
and read back as that message."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from juggler_interfaces import conversions as conv
from juggler_interfaces.cdr_writers import (
    JointReferenceTrajectoryWriter,
    ball_state_trajectory_bytes,
)
from juggler_msgs.msg import BallState, BallStateTrajectory, JointReferenceTrajectory


def _same_but_padding(ours: bytes, rclpys: bytes) -> bool:
    """Equal length, and every byte equal where ours is not a zero (padding) byte."""
    return len(ours) == len(rclpys) and all(a == b for a, b in zip(ours, rclpys) if a)


def _random_ticks(rng: np.random.Generator) -> list[tuple[int, list[conv.Ball]]]:
    t0 = int(rng.integers(0, 2_000_000_000_000_000_000))
    ticks = []
    for k in range(int(rng.integers(1, 14))):
        balls = [conv.Ball(int(rng.integers(-5, 100)), rng.normal(size=3), rng.normal(size=3),
                           rng.normal(size=(6, 6)),
                           int(rng.choice([BallState.STATUS_TRACKING, BallState.STATUS_COASTING,
                                           BallState.STATUS_LOST])),
                           int(rng.integers(0, t0 + 1)))
                 for _ in range(int(rng.integers(0, 4)))]
        ticks.append((t0 + 2_000_000 * k, balls))
    return ticks


def test_ball_state_trajectories_are_the_bytes_rclpy_serializes():
    rng = np.random.default_rng(1)
    for _ in range(200):
        ticks = _random_ticks(rng)
        data = ball_state_trajectory_bytes(ticks)
        assert _same_but_padding(data, serialize_message(conv.ball_state_trajectory(ticks)))
        assert deserialize_message(data, BallStateTrajectory) == conv.ball_state_trajectory(ticks)


@pytest.mark.parametrize('names', [['j1', 'j2', 'j3'], ['shoulder_pan_joint'] * 6, ['a']])
def test_joint_reference_trajectories_are_the_bytes_rclpy_serializes(names):
    rng = np.random.default_rng(2)
    n = len(names)
    for _ in range(100):
        t0 = int(rng.integers(0, 2_000_000_000_000_000_000))
        points = [(t0 + 2_000_000 * k, rng.normal(size=n), rng.normal(size=n), rng.normal(size=n),
                   int(rng.integers(0, t0 + 1))) for k in range(int(rng.integers(1, 14)))]
        built = conv.joint_reference_trajectory(
            [conv.joint_reference(s, names, q, qd, qdd, e) for s, q, qd, qdd, e in points])
        data = JointReferenceTrajectoryWriter(names)(points)
        assert _same_but_padding(data, serialize_message(built))
        assert deserialize_message(data, JointReferenceTrajectory) == built


def test_bad_bursts_are_refused():
    with pytest.raises(ValueError, match='at least one tick'):
        ball_state_trajectory_bytes([])
    with pytest.raises(ValueError, match='at least one point'):
        JointReferenceTrajectoryWriter(['a'])([])
    with pytest.raises(ValueError, match='2 values for 3 joints'):
        JointReferenceTrajectoryWriter(['a', 'b', 'c'])([(0, [0.0] * 3, [0.0] * 2, [0.0] * 3, 0)])
    with pytest.raises(ValueError, match='>= 0 ns'):
        ball_state_trajectory_bytes([(-1, [])])
    with pytest.raises(ValueError):    # a covariance of 35 values
        ball_state_trajectory_bytes([(0, [conv.Ball(0, np.zeros(3), np.zeros(3),
                                                    np.zeros(35))])])
