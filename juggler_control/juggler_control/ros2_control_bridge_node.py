"""ros2_control_bridge: the Juggler arm contract on top of ros2_control's effort controllers.

Between the graph (``joint_torque_cmd`` in, ``joint_states`` out, the topics juggler_sim speaks)
and a ros2_control stack running ``forward_command_controller`` on the effort interface and
``joint_state_broadcaster`` (effort_bridge.py has the rules):

* ``joint_torque_cmd`` (juggler_msgs/JointTorqueCommand) -> ``/<controller>/commands``
  (std_msgs/Float64MultiArray, the ``joints`` order of the controller), published at once;
* a steady timer at ``watchdog_rate`` publishes zero effort while the newest accepted command is
  older than ``command_timeout`` (forward_command_controller keeps applying its last command
  forever, so without this a dead torque controller leaves the arm under its last torque);
  a refused command (names, length, NaN / inf, stamp) also gives zero effort at once;
* ``hardware_joint_states`` (the broadcaster's output; default
  ``/joint_state_broadcaster/joint_states``, what it publishes with ``use_local_topics: true``)
  -> ``joint_states`` with the robot's joints only, in datasheet order, the stamp kept; extra
  joints are dropped, any order is fine, a message without the robot's joints or velocities is
  refused and counted.

One commander, as juggler_sim has it (``juggler_interfaces.commander_gate``): a command whose
``header.frame_id`` is not the commander's id (``commander``; ``''`` = the first id seen) is
refused and counted (``rejected/second_commander``) and changes nothing (the commander's torque
stays applied); other publishers on ``joint_torque_cmd`` are reported
(``second_commander_publishers``).

Parameters: ``robot`` (buehgler | wall_arm: the default ``joints`` and ``effort_limits`` from the
controller's datasheet), ``joints`` (the controller's joint names, in its order), ``controller``
(its name), ``effort_limits`` (N m, clip; empty: none), ``command_timeout`` (s, on this node's
clock, the same clock as the commands' stamps: use_sim_time as the graph), ``watchdog_rate``.
Every refusal is counted on /diagnostics (``rejected/<reason>``), as are ``commands``,
``zero_effort_published`` and ``joint_states``.
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from juggler_control.effort_bridge import EffortBridge
from juggler_description.buehgler_kinematics import load_arm_datasheet
from juggler_description.wall_arm_kinematics import load_wall_arm
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.commander_gate import CommanderGate, report_intruders
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.parameters import describe as _d
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import JointTorqueCommand

#: what the broadcaster publishes on with ``use_local_topics: true``
DEFAULT_HARDWARE_JOINT_STATES = '/joint_state_broadcaster/joint_states'
#: best effort subscribes to reliable and best-effort publishers alike (drivers differ)
HARDWARE_STATE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)


def robot_joints(robot: str) -> tuple[list[str], list[float]]:
    """Joint names and torque limits of a packaged robot's controller datasheet."""
    if robot == 'buehgler':
        sheet = load_arm_datasheet(None).joints
        return list(sheet.names), [float(t) for t in sheet.torque_max]
    if robot == 'wall_arm':
        arm = load_wall_arm(None)
        return list(arm.names), [float(t) for t in arm.torque_max]
    raise ValueError(f'robot must be "buehgler" or "wall_arm", got {robot!r}')


class Ros2ControlBridgeNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('ros2_control_bridge', **kwargs)
        p = self.declare_parameter
        robot = p(
            "robot", "buehgler", _d('"buehgler" or "wall_arm" (default joints, limits)')
        ).value
        names, limits = robot_joints(robot)
        joints = list(p('joints', names, _d('forward_command_controller joints, its order')).value)
        limits = list(p('effort_limits', limits if joints == names else [0.0],
                        _d('N m per joint, clip ([0.0]: none)')).value)
        controller = p('controller', 'effort_controller',
                       _d('forward_command_controller name: publishes /<name>/commands')).value
        timeout = p('command_timeout', 0.02, _d('older command -> zero effort, s')).value
        rate = p('watchdog_rate', 200.0, _d('zero-effort check and republish rate, Hz')).value
        state_topic = p('hardware_joint_states', DEFAULT_HARDWARE_JOINT_STATES,
                        _d('joint_state_broadcaster output')).value
        commander = p('commander', '', _d('the commander id (header.frame_id) whose commands '
                                          "are applied; '' = the first one seen")).value
        self.commander = CommanderGate(commander or None)
        self.bridge = EffortBridge(joints, float(timeout), [] if limits == [0.0] else limits)
        self.diag = NodeDiagnostics(self)
        self.effort_pub = self.create_publisher(Float64MultiArray,
                                                f'/{controller.strip("/")}/commands', qos.COMMAND)
        self.state_pub = self.create_publisher(JointState, topics.JOINT_STATES, qos.SENSOR)
        self.create_subscription(JointTorqueCommand, topics.JOINT_TORQUE_CMD, self._on_command,
                                 qos.COMMAND)
        self.create_subscription(JointState, state_topic, self._on_state, HARDWARE_STATE_QOS)
        self.create_timer(1.0 / float(rate), self._watchdog,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(1.0, self._report_intruders,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._zeroed = False

    def _report_intruders(self) -> None:
        report_intruders(self, self.commander, self.diag.counts, topics.JOINT_TORQUE_CMD)

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _publish(self, effort) -> None:
        self.effort_pub.publish(Float64MultiArray(data=[float(e) for e in effort]))

    def _on_command(self, msg: JointTorqueCommand) -> None:
        if not self.commander.admit(msg.header.frame_id):
            self.diag.reject('second_commander', f'command from {msg.header.frame_id!r} '
                             f'refused: the commander is {self.commander.commander!r}')
            return
        out = self.bridge.command(msg.name, msg.effort, to_ns(msg.header.stamp), self._now_ns())
        if out.refused:
            self.diag.reject(out.refused, f'{out.detail}; zero effort sent')
            self.diag.count('zero_effort_published')
        else:
            self.diag.count('commands')
        self._publish(out.effort)

    def _watchdog(self) -> None:
        zeros = self.bridge.watchdog(self._now_ns())
        if zeros is None:
            self._zeroed = False
            return
        if not self._zeroed:
            self.get_logger().warning('no fresh joint_torque_cmd: zero effort until one comes',
                                      throttle_duration_sec=5.0)
        self._zeroed = True
        self.diag.count('zero_effort_published')
        self._publish(zeros)

    def _on_state(self, msg: JointState) -> None:
        try:
            q, qd, tau = self.bridge.joint_state(msg.name, msg.position, msg.velocity, msg.effort)
        except ValueError as exc:
            self.diag.reject('bad_joint_state', str(exc))
            return
        self.diag.count('joint_states')
        self.state_pub.publish(conv.joint_state(to_ns(msg.header.stamp), self.bridge.joints,
                                                q, qd, tau))


NODE_CLASS = Ros2ControlBridgeNode


def main(args: list[str] | None = None) -> None:
    run_node(Ros2ControlBridgeNode, args)


if __name__ == '__main__':
    main()
