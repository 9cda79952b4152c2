"""A raw subscriber's view of the control-rate messages holds what rclpy's typed message does,
for any names, frame ids and array lengths a driver may send (empty ones too), and bytes that
do not decode are refused with ValueError."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from juggler_interfaces import cdr_views
from juggler_interfaces import conversions as conv
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import JointReference, JointTorqueCommand


def _names(rng: np.random.Generator, n: int) -> list[str]:
    return [''.join(rng.choice(list('abcdefghij_0123456789'), int(rng.integers(0, 12))))
            for _ in range(n)]


def _floats(rng: np.random.Generator) -> list[float]:
    return rng.normal(size=int(rng.integers(0, 7))).tolist()


def _stamped(msg, rng: np.random.Generator):
    msg.header.stamp.sec = int(rng.integers(-2**31, 2**31))
    msg.header.stamp.nanosec = int(rng.integers(0, 10**9))
    msg.header.frame_id = ''.join(rng.choice(list('/abcxyz_'), int(rng.integers(0, 20))))
    return msg


def _same_header(view, msg) -> None:
    assert (view.header.stamp.sec, view.header.stamp.nanosec, view.header.frame_id) == \
        (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id)


def test_joint_state_view_equals_the_message():
    rng = np.random.default_rng(0)
    for _ in range(300):
        msg = _stamped(JointState(name=_names(rng, int(rng.integers(0, 6))),
                                  position=_floats(rng), velocity=_floats(rng),
                                  effort=_floats(rng)), rng)
        view = cdr_views.JointStateView(serialize_message(msg))
        _same_header(view, msg)
        assert view.name == list(msg.name)
        for field in ('position', 'velocity', 'effort'):
            assert list(getattr(view, field)) == list(getattr(msg, field))


def test_command_and_reference_views_equal_the_messages():
    rng = np.random.default_rng(1)
    for _ in range(300):
        names = _names(rng, int(rng.integers(0, 6)))
        cmd = _stamped(JointTorqueCommand(name=names, effort=_floats(rng)), rng)
        cmd.source_exposure.sec, cmd.source_exposure.nanosec = int(rng.integers(2**31)), 7
        view = cdr_views.JointTorqueCommandView(serialize_message(cmd))
        _same_header(view, cmd)
        assert view.name == names and list(view.effort) == list(cmd.effort)
        assert to_ns(view.source_exposure) == to_ns(cmd.source_exposure)
        ref = _stamped(JointReference(name=names, position=_floats(rng), velocity=_floats(rng),
                                      acceleration=_floats(rng)), rng)
        ref.source_exposure.sec, ref.source_exposure.nanosec = 3, int(rng.integers(10**9))
        view = cdr_views.JointReferenceView(serialize_message(ref))
        _same_header(view, ref)
        for field in ('position', 'velocity', 'acceleration'):
            assert list(getattr(view, field)) == list(getattr(ref, field))
        assert to_ns(view.source_exposure) == to_ns(ref.source_exposure)


def test_the_conversions_read_a_view_as_the_message():
    names = ['joint1', 'joint2', 'joint3']
    q = np.array([0.1, -1.2, 0.3])
    js = conv.joint_state(12_345_000_000, ['joint3', 'gripper', 'joint1', 'joint2'],
                          [0.3, 9.0, 0.1, -1.2], [3.0, 9.0, 1.0, 2.0], [])
    view = cdr_views.JointStateView(serialize_message(js))
    for a, b in zip(conv.joint_state_from_msg(view, names), conv.joint_state_from_msg(js, names)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, [1.0, 2.0, 3.0])
    cmd = conv.torque_command(5, names, q)
    np.testing.assert_array_equal(
        conv.efforts_from_msg(cdr_views.JointTorqueCommandView(serialize_message(cmd)), names), q)
    bad = conv.torque_command(5, names, [1.0, float('nan'), 2.0])
    with pytest.raises(ValueError, match='must be finite'):
        conv.efforts_from_msg(cdr_views.JointTorqueCommandView(serialize_message(bad)), names)


def test_bytes_that_do_not_decode_are_refused():
    data = serialize_message(conv.joint_state(5, ['joint1'], [1.0], [2.0], [3.0]))
    for cut in (0, 3, 10, len(data) - 1):
        with pytest.raises(ValueError):
            cdr_views.JointStateView(data[:cut])
    # a float64[] count far past the end of the message
    huge = bytearray(serialize_message(conv.torque_command(5, [], [])))
    huge[-12:-8] = (2**30).to_bytes(4, 'little')
    with pytest.raises(ValueError):
        cdr_views.JointTorqueCommandView(bytes(huge))


def test_ball_state_array_view_equals_the_message():
    rng = np.random.default_rng(4)
    for _ in range(100):
        balls = [conv.Ball(int(rng.integers(-5, 50)), rng.normal(size=3), rng.normal(size=3),
                           rng.normal(size=(6, 6)), int(rng.integers(3)),
                           int(rng.integers(1 << 40))) for _ in range(int(rng.integers(0, 4)))]
        msg = _stamped(conv.ball_state_array(0, balls), rng)
        view = cdr_views.BallStateArrayView(serialize_message(msg))
        _same_header(view, msg)
        assert len(view.balls) == len(balls)
        for got, want in zip(conv.balls_from_msg(view), conv.balls_from_msg(msg)):
            assert (got.id, got.status, got.last_measurement_ns) == \
                (want.id, want.status, want.last_measurement_ns)
            for field in ('position', 'velocity', 'covariance'):
                np.testing.assert_array_equal(getattr(got, field), getattr(want, field))


def test_big_endian_bytes_read_as_little_endian_ones():
    """A CDR_BE writer (representation id 0x0000): the same command, every field swapped."""
    import struct
    body = struct.pack('>iII', 12, 345, 4) + b'/tc\0' + struct.pack('>I', 1) + \
        struct.pack('>I', 3) + b'j1\0' + b'\0' + struct.pack('>I', 2) + \
        struct.pack('>2d', 1.5, -2.25) + struct.pack('>iI', 6, 7)
    view = cdr_views.JointTorqueCommandView(b'\0\0\0\0' + body)
    assert (view.header.stamp.sec, view.header.stamp.nanosec, view.header.frame_id) == \
        (12, 345, '/tc')
    assert view.name == ['j1'] and view.effort == (1.5, -2.25)
    assert (view.source_exposure.sec, view.source_exposure.nanosec) == (6, 7)


def test_trajectory_views_equal_the_messages():
    """The per-tick messages nested in a trajectory read as they do alone (CDR alignment runs
    from the body's start, so a nested message's fields may sit at other paddings)."""
    from rclpy.serialization import deserialize_message

    from juggler_msgs.msg import JointReferenceTrajectory
    rng = np.random.default_rng(7)
    for _ in range(60):
        ticks = [(int(rng.integers(1 << 40)),
                  [conv.Ball(int(rng.integers(-5, 50)), rng.normal(size=3), rng.normal(size=3),
                             rng.normal(size=(6, 6)), int(rng.integers(3)),
                             int(rng.integers(1 << 40)))
                   for _ in range(int(rng.integers(0, 3)))])
                 for _ in range(int(rng.integers(1, 13)))]
        msg = _stamped(conv.ball_state_trajectory(ticks), rng)
        for s in msg.states:
            _stamped(s, rng)
        view = cdr_views.BallStateTrajectoryView(serialize_message(msg))
        _same_header(view, msg)
        assert len(view.states) == len(msg.states)
        for got, want in zip(view.states, msg.states):
            _same_header(got, want)
            for a, b in zip(conv.balls_from_msg(got), conv.balls_from_msg(want)):
                assert (a.id, a.status, a.last_measurement_ns) == \
                    (b.id, b.status, b.last_measurement_ns)
                for field in ('position', 'velocity', 'covariance'):
                    np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        names = _names(rng, int(rng.integers(0, 6)))
        points = [_stamped(JointReference(name=names, position=_floats(rng),
                                          velocity=_floats(rng), acceleration=_floats(rng)), rng)
                  for _ in range(int(rng.integers(1, 13)))]
        for point in points:
            point.source_exposure.sec = int(rng.integers(2**31))
        traj = _stamped(conv.joint_reference_trajectory(points), rng)
        data = serialize_message(traj)
        assert deserialize_message(data, JointReferenceTrajectory) == traj
        view = cdr_views.JointReferenceTrajectoryView(data)
        _same_header(view, traj)
        assert len(view.points) == len(points)
        for got, want in zip(view.points, points):
            _same_header(got, want)
            assert got.name == list(want.name)
            for field in ('position', 'velocity', 'acceleration'):
                assert list(getattr(got, field)) == list(getattr(want, field))
            assert to_ns(got.source_exposure) == to_ns(want.source_exposure)
    with pytest.raises(ValueError):     # a point count past the end
        cdr_views.JointReferenceTrajectoryView(data[:len(data) // 2])
