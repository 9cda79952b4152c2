"""A refilled message carries what one built by the conversions does, at every refill (so a
node's output does not depend on what the message held before): compared as the messages a
reader gets from their serialized bytes (the bytes themselves differ only in CDR's alignment
padding, which the serializer leaves uninitialized)."""

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message

from juggler_interfaces import conversions as conv
from juggler_interfaces import reused_messages as reused

NAMES = ['joint1', 'joint2', 'joint3']


def received(msg):
    """What a reader of ``msg`` gets (a message of its type, from its CDR bytes)."""
    return deserialize_message(serialize_message(msg), type(msg))


def _vectors(rng: np.random.Generator, n: int = 3) -> list[np.ndarray]:
    return [rng.normal(size=n) for _ in range(3)]


def test_joint_state_refill_equals_build():
    rng = np.random.default_rng(0)
    out = reused.JointStateOut(NAMES)
    for k in range(20):
        q, qd, tau = _vectors(rng)
        stamp = k * 2_000_000 + 1_765_000_000_000_000_000 * (k % 2)
        assert received(out.fill(stamp, q, qd, tau)) == \
            received(conv.joint_state(stamp, NAMES, q, qd, tau))


def test_torque_command_and_reference_refill_equal_build():
    rng = np.random.default_rng(1)
    cmd_out = reused.TorqueCommandOut(NAMES, '/torque_controller')
    ref_out = reused.JointReferenceOut(NAMES)
    for k in range(20):
        q, qd, qdd = _vectors(rng)
        built = conv.torque_command(k * 2_000_000, NAMES, q, 7 * k)
        built.header.frame_id = '/torque_controller'
        assert received(cmd_out.fill(k * 2_000_000, q, 7 * k)) == \
            received(built)
        assert received(ref_out.fill(k * 2_000_000, q, qd, qdd, 3 * k)) == \
            received(conv.joint_reference(k * 2_000_000, NAMES, q, qd, qdd, 3 * k))


def test_ball_state_array_refill_equals_build_as_balls_come_and_go():
    rng = np.random.default_rng(2)
    out = reused.BallStateArrayOut()
    for k, n in enumerate([1, 2, 0, 3, 1, 2]):
        balls = [conv.Ball(i + k, rng.normal(size=3), rng.normal(size=3),
                           rng.normal(size=(6, 6)), int(rng.integers(3)),
                           int(rng.integers(1 << 40))) for i in range(n)]
        assert received(out.fill(k * 2_000_000, balls)) == \
            received(conv.ball_state_array(k * 2_000_000, balls))


def test_ball_truth_refill_equals_build_as_balls_are_parked_and_spawned():
    rng = np.random.default_rng(3)
    out = reused.BallTruthOut()
    for k, active in enumerate([[0], [0, 1], [1], [], [0, 1, 2], [2]]):
        ids = np.array(active, dtype=int)
        p, v = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        built = conv.ball_state_array(k * 2_000_000, [conv.Ball(i, p[i], v[i]) for i in ids])
        assert received(out.fill(k * 2_000_000, ids, p[ids], v[ids])) == \
            received(built)
