"""The shared message conversions: round trips and the errors bad input gets."""

import numpy as np
import pytest

from juggler_interfaces import conversions as conv
from juggler_interfaces.stamps import from_ns, sec_to_ns, to_ns

NAMES = ['joint1', 'joint2', 'joint3']


def test_stamp_round_trip_is_exact():
    for ns in [0, 1, 999_999_999, 1_000_000_000, 123_456_789_012]:
        assert to_ns(from_ns(ns)) == ns
    assert sec_to_ns(0.002) == 2_000_000


def test_ball_state_round_trip():
    cov = np.arange(36.0).reshape(6, 6)
    ball = conv.Ball(4, np.array([0.1, -0.2, 0.7]), np.array([0.0, 0.5, -3.0]), cov, 1, 77)
    back = conv.balls_from_msg(conv.ball_state_array(5_000_000, [ball]))[0]
    assert back.id == 4 and back.status == 1 and back.last_measurement_ns == 77
    np.testing.assert_array_equal(back.position, ball.position)
    np.testing.assert_array_equal(back.covariance, cov)


def test_torque_command_is_reordered_by_name():
    msg = conv.torque_command(0, ['joint3', 'joint1', 'joint2'], [3.0, 1.0, 2.0])
    np.testing.assert_array_equal(conv.efforts_from_msg(msg, NAMES), [1.0, 2.0, 3.0])


@pytest.mark.parametrize('names, efforts, complaint', [
    (['joint1', 'joint2'], [1.0, 2.0], 'missing joints'),
    (['joint1', 'joint2', 'joint3'], [1.0, 2.0], '2 values for 3 joint names'),
    (['joint1', 'joint2', 'elbow'], [1.0, 2.0, 3.0], "unknown joint names ['elbow']"),
    (['joint1', 'joint2', 'joint3'], [1.0, float('nan'), 3.0], 'must be finite'),
    (['joint1', 'joint2', 'joint3'], [1.0, float('inf'), 3.0], 'must be finite'),
])
def test_bad_torque_command_names_the_problem(names, efforts, complaint):
    msg = conv.torque_command(0, names, efforts) if len(names) == len(efforts) else \
        conv.JointTorqueCommand(name=names, effort=efforts)
    with pytest.raises(ValueError, match=complaint.replace('[', r'\[').replace(']', r'\]')):
        conv.efforts_from_msg(msg, NAMES)


def test_joint_state_takes_the_named_joints_and_ignores_extra_ones():
    # joint_state_broadcaster publishes every joint the hardware has, in its own order, with NaN
    # for an interface a joint lacks
    msg = conv.joint_state(0, ['gripper', 'joint3', 'joint1', 'joint2'],
                           [float('nan'), 3.0, 1.0, 2.0], [float('nan'), 0.3, 0.1, 0.2], [])
    q, qd = conv.joint_state_from_msg(msg, NAMES)
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(qd, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(conv.joint_positions_from_msg(msg, NAMES), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match='missing joints'):
        conv.joint_state_from_msg(conv.joint_state(0, ['joint1', 'gripper'], [1.0, 0.0],
                                                   [0.0, 0.0], []), NAMES)
