"""The wall_law and torque_controller (wall_arm) shells in one process, messages handed in directly
(no DDS traffic): parameters, joint names (J4 locked: five joints), stamps one period ahead, the
task-space torque equal to the core's."""

import os

import numpy as np
import pytest
import rclpy  # a dependency of the package: missing, the test fails instead of skipping
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message

from juggler_control import torque_controller_node, wall_law_node
from juggler_control.racket_reference import JointReference, pose_reference
from juggler_control.task_space_control import TaskSpaceController
from juggler_description.robot_models import home_pose
from juggler_description.wall_arm_kinematics import racket_pose
from juggler_interfaces import conversions as conv
from juggler_msgs.msg import JointReferenceTrajectory

NAMES = ['joint1', 'joint2', 'joint3', 'joint5', 'joint6']
HOME = np.array(home_pose('wall_arm'))


@pytest.fixture
def context():
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=(os.getpid() % 90) + 5)
    yield ctx
    ctx.try_shutdown()


def make(cls, context, **params):
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return cls(context=context, parameter_overrides=overrides)


def captured(pub):
    out = []
    pub.publish = out.append
    return out


def test_node_classes_and_entry_points():
    assert wall_law_node.NODE_CLASS is wall_law_node.WallLawNode and callable(wall_law_node.main)
    assert torque_controller_node.NODE_CLASS is torque_controller_node.TorqueControllerNode


def test_wall_law_node_publishes_one_period_ahead(context):
    node = make(wall_law_node.WallLawNode, context, x_bd=0.66)
    try:
        assert node.joint_names == NAMES
        assert node.reference.target.x_bd == 0.66 and node.reference.target.k_h == 0.2
        out = captured(node.ref_pub)
        ball = conv.Ball(0, np.array([0.66, -0.25, 0.7]), np.zeros(3))
        # one frame's burst of two ticks, the ball lost at the second: the ready pose
        node._on_states(conv.ball_state_trajectory([(10_000_000, [ball]), (12_000_000, [])]))
        assert len(out) == 1, 'one reference trajectory per burst'
        points = deserialize_message(out[0], JointReferenceTrajectory).points   # sent as bytes
        assert [m.header.stamp.nanosec for m in points] == [12_000_000, 14_000_000]
        q, qd, qdd = conv.reference_from_msg(points[0], NAMES)
        assert racket_pose(q)[:2] == pytest.approx([0.66, -0.25], abs=0.01)   # under the ball
        q, qd, qdd = conv.reference_from_msg(points[1], NAMES)
        assert racket_pose(q) == pytest.approx([0.66, -0.25, 0.35 - 0.0215, 0.0, 0.0], abs=1e-9)
        assert not qd.any() and not qdd.any()
    finally:
        node.destroy_node()


def test_task_space_torque_controller_matches_the_core(context):
    node = make(torque_controller_node.TorqueControllerNode, context, robot='wall_arm',
                control_space='task', reference_delay=0.002)
    try:
        assert node.joint_names == NAMES
        out = captured(node.cmd_pub)
        ref = JointReference(HOME + 0.01, np.full(5, 0.1), np.full(5, -0.2))
        node._on_reference(conv.joint_reference(4_000_000, NAMES, ref.q, ref.qd, ref.qdd))
        node._on_state(conv.joint_state(0, NAMES, HOME, np.zeros(5), np.zeros(5)))        # hold
        node._on_state(conv.joint_state(4_000_000, NAMES, HOME, np.ones(5) * 0.05, np.zeros(5)))
        assert len(out) == 2
        core = TaskSpaceController()
        pose = pose_reference(ref)
        expected = core.torque(HOME, np.ones(5) * 0.05, pose.x, pose.xd, pose.xdd)
        assert conv.efforts_from_msg(out[1], NAMES) == pytest.approx(expected, rel=1e-12)
        hold = conv.efforts_from_msg(out[0], NAMES)
        assert np.all(np.abs(hold) <= core.arm.torque_max)
    finally:
        node.destroy_node()


@pytest.mark.parametrize('robot, space, ok', [
    ('wall_arm', 'joint', True), ('buehgler', 'joint', True),
    ('buehgler', 'task', False), ('wall_arm', 'cartesian', False)])
def test_robot_and_control_space_combinations(context, robot, space, ok):
    if not ok:
        with pytest.raises(ValueError, match='control_space'):
            make(torque_controller_node.TorqueControllerNode, context, robot=robot,
                 control_space=space)
        return
    node = make(torque_controller_node.TorqueControllerNode, context, robot=robot,
                control_space=space)
    try:
        assert len(node.joint_names) == (5 if robot == 'wall_arm' else 3)
    finally:
        node.destroy_node()
