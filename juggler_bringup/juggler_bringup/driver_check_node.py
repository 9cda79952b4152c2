"""``juggler check-driver``: attach to a running driver alone and check the hardware contract.

The checker plays the torque controller (the only commander: a driver must be run without the
graph). Phases, on the wall clock:

1. **listen** (``listen`` s): answer every joint state with the computed-torque hold of the
   first position (the controller's own model, juggler_control), stamped with that joint
   state's stamp, while recording joint_states, both cameras' images and camera_info and
   /diagnostics;
2. **hold** (``listen`` s more, images no longer taken: 36 MB/s through Python would delay the
   commands): the hold is judged here;
3. **refusals**: one NaN command, one with wrong names, one of the wrong length (the hold goes
   on between them); each must raise the driver's ``rejected/*`` count on /diagnostics;
4. **silence**: no more commands; the reported effort must go to zero within
   ``command_timeout`` of the last command's stamp.

The recordings go to the checks of :mod:`driver_check` and a PASS / FAIL table. Subscriptions use
the graph's QoS, so a driver the graph could not hear (a best-effort publisher) fails here too.
Needs a real-time driver (a lockstep simulator would stop when the commands do).
"""

from __future__ import annotations

import time
from collections import Counter
from typing import Callable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, JointState

from juggler_bringup.driver_check import (
    CameraStream,
    Check,
    JointStream,
    Limits,
    check_camera,
    check_hold,
    check_joint_stream,
    check_refusals,
    check_stale,
    check_stereo_pair,
    sustained_zero,
)
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import JointTorqueCommand

COMMANDER_ID = '/juggler_check_driver'


def hold_controller(robot: str) -> tuple[list[str], Callable[[np.ndarray, np.ndarray,
                                                                np.ndarray], np.ndarray]]:
    """Joint names and the hold torque(q, qd, q_hold) of the controller's model of ``robot``."""
    if robot == 'buehgler':
        from juggler_control.arm_dynamics import ArmDynamics
        from juggler_control.computed_torque import ComputedTorqueController, TrackingGains
        from juggler_description.buehgler_kinematics import load_arm_datasheet
        sheet = load_arm_datasheet(None)
        ctl = ComputedTorqueController(ArmDynamics(sheet), sheet.joints, TrackingGains())
        return list(sheet.joints.names), lambda q, qd, qh: ctl.hold(q, qd, qh).tau
    if robot == 'wall_arm':
        from juggler_control.computed_torque import (
            DEFAULT_NATURAL_FREQUENCY,
            ComputedTorqueController,
            TrackingGains,
        )
        from juggler_control.task_space_control import wall_arm_dynamics
        from juggler_description.robot_models import home_pose
        from juggler_description.wall_arm_kinematics import load_wall_arm
        arm = load_wall_arm(None)
        gains = TrackingGains.from_frequency(DEFAULT_NATURAL_FREQUENCY, dof=len(arm.names))
        ctl = ComputedTorqueController(wall_arm_dynamics(arm), arm, gains,
                                       nominal_pose=np.array(home_pose('wall_arm')))
        return list(arm.names), lambda q, qd, qh: ctl.hold(q, qd, qh).tau
    raise ValueError(f'robot must be buehgler or wall_arm, got {robot!r}')


class DriverChecker(Node):
    def __init__(self, robot: str, left_ns: str, right_ns: str, **kwargs) -> None:
        super().__init__('juggler_check_driver', **kwargs)
        self.joints, self._hold_torque = hold_controller(robot)
        self.js = JointStream()
        self.cams = {'left': CameraStream(), 'right': CameraStream()}
        self.rejected: dict[str, int] = {}  # status name -> total rejected/* count
        self.commanding = False
        self.q_hold: np.ndarray | None = None
        self.sent: list[tuple[int, np.ndarray]] = []  # (stamp, effort) of the hold commands
        self.last_command_ns: int | None = None
        self.pub = self.create_publisher(JointTorqueCommand, topics.JOINT_TORQUE_CMD,
                                         qos.COMMAND)
        self.create_subscription(JointState, topics.JOINT_STATES, self._record_joints, qos.SENSOR)
        # the hold answers the newest state only: a reader of depth 1 drops a backlog (a checker
        # late by more than command_timeout would make the driver zero the torque)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joints,
                                 QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        self.camera_subs = []
        for side, ns in (('left', left_ns), ('right', right_ns)):
            self.camera_subs += [
                self.create_subscription(Image, f'{ns}/image_raw',
                                         lambda m, s=side: self._on_image(s, m), qos.IMAGE),
                self.create_subscription(CameraInfo, f'{ns}/camera_info',
                                         lambda m, s=side: self._on_info(s, m), qos.SENSOR)]
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.EVENTS)

    def stop_cameras(self) -> None:
        """Unsubscribe the images: 36 MB/s through Python would delay the hold's commands."""
        for sub in self.camera_subs:
            self.destroy_subscription(sub)
        self.camera_subs = []

    def _record_joints(self, msg: JointState) -> None:
        self.js.add(msg.name, to_ns(msg.header.stamp), msg.position, msg.velocity, msg.effort)

    def _on_joints(self, msg: JointState) -> None:
        stamp = to_ns(msg.header.stamp)
        if not self.commanding or (self.last_command_ns or -1) >= stamp:
            return
        try:
            q, qd = conv.joint_state_from_msg(msg, self.joints)
        except ValueError:
            return  # counted by the joint-stream checks
        if self.q_hold is None:
            self.q_hold = q.copy()
        tau = np.asarray(self._hold_torque(q, qd, self.q_hold), float)
        self.send(self.joints, list(tau), stamp)
        self.sent.append((stamp, tau))

    def send(self, names: list[str], effort: list[float], stamp_ns: int) -> None:
        cmd = conv.torque_command(stamp_ns, self.joints, np.zeros(len(self.joints)))
        cmd.name, cmd.effort = list(names), [float(e) for e in effort]
        cmd.header.frame_id = COMMANDER_ID
        self.pub.publish(cmd)
        self.last_command_ns = stamp_ns

    def _on_image(self, side: str, msg: Image) -> None:
        self.cams[side].images.append((to_ns(msg.header.stamp), msg.encoding, msg.width,
                                       msg.height))

    def _on_info(self, side: str, msg: CameraInfo) -> None:
        self.cams[side].info_stamps_ns.append(to_ns(msg.header.stamp))
        self.cams[side].info = msg

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.name.endswith('juggler_check_driver'):
                continue
            total = 0
            for v in s.values:
                if v.key.startswith('rejected/'):
                    try:
                        total += int(v.value)
                    except ValueError:
                        pass
            self.rejected[s.name] = total


class CheckRun:
    """Runs the phases on a DriverChecker and returns the checks."""

    def __init__(self, node: DriverChecker, limits: Limits, listen_s: float) -> None:
        self.node, self.limits, self.listen_s = node, limits, listen_s
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)

    def spin_for(self, seconds: float, until: Callable[[], bool] = lambda: False) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if until():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return until()

    def _refusal(self, kind: str) -> int:
        """Send one bad command of ``kind``; the rise of the driver's rejected total."""
        node = self.node
        before = sum(node.rejected.values())
        seen = dict(node.rejected)
        stamp = node.js.stamps_ns[-1]
        n = len(node.joints)
        if kind == 'NaN':
            node.send(node.joints, [float('nan')] * n, stamp)
        elif kind == 'wrong names':
            node.send([f'not_{j}' for j in node.joints], [0.0] * n, stamp)
        else:
            node.send(node.joints, [0.0] * (n + 1), stamp)
        # /diagnostics comes at ~1 Hz: wait for two fresh reports of the driver's statuses
        self.spin_for(2.5, lambda: sum(node.rejected.values()) > before)
        return sum(node.rejected.values()) - sum(seen.values())

    def run(self) -> list[Check]:
        node, limits = self.node, self.limits
        if not self.spin_for(10.0, lambda: len(node.js.stamps_ns) > 0):
            return check_joint_stream(node.js, node.joints, limits)
        node.commanding = True  # hold from the first state: the arm never drops
        self.spin_for(self.listen_s)  # cameras, joint states, the hold settling
        node.stop_cameras()
        hold_start = len(node.js.stamps_ns)
        self.spin_for(self.listen_s)
        hold_end = len(node.js.stamps_ns)
        q_end = self._positions(hold_end - 1)
        half = node.sent[len(node.sent) // 2:]
        reported = self._efforts(range((hold_start + hold_end) // 2, hold_end))
        checks = check_joint_stream(node.js, node.joints, limits)
        for side in ('left', 'right'):
            checks += check_camera(side, node.cams[side], limits)
        checks += check_stereo_pair(node.cams['left'], node.cams['right'], limits)
        if node.q_hold is not None and q_end is not None:
            commanded = np.median([t for _, t in half], axis=0) if half else np.zeros(0)
            checks += check_hold(node.q_hold, q_end, commanded,
                                 np.median(reported, axis=0) if reported.size else np.zeros(0),
                                 limits, _zero_share(reported, limits.zero_effort))
        counted = Counter()
        self.spin_for(1.5)  # a first /diagnostics report of the driver, as the baseline
        for kind in ('NaN', 'wrong names', 'wrong length'):
            counted[kind] = self._refusal(kind)
        checks += check_refusals(counted, ['NaN', 'wrong names', 'wrong length'])
        node.commanding = False
        last = node.last_command_ns
        start = len(node.js.stamps_ns)
        self.spin_for(max(0.5, 20 * limits.command_timeout))
        zero = sustained_zero(node.js.stamps_ns[start:], node.js.efforts[start:], last,
                              limits.zero_effort)
        period = int(np.median(np.diff(node.js.stamps_ns))) if len(node.js.stamps_ns) > 2 else 0
        checks.append(check_stale(last, zero, limits, period, node.js.stamps_ns[start:]))
        return checks

    def _positions(self, i: int) -> np.ndarray | None:
        js = self.node.js
        return _ordered(js.names[i], js.positions[i], self.node.joints) if i >= 0 else None

    def _efforts(self, rows) -> np.ndarray:
        js = self.node.js
        out = [_ordered(js.names[i], js.efforts[i], self.node.joints) for i in rows]
        return np.array([e for e in out if e is not None])


def _zero_share(efforts: np.ndarray, zero: float) -> float:
    """Share of joint states in the hold with every effort zero (commands arriving stale)."""
    if efforts.size == 0:
        return 0.0
    return float(np.mean(np.max(np.abs(efforts), axis=1) <= zero))


def _ordered(names: list[str], values: list[float], joints: list[str]) -> np.ndarray | None:
    """values of ``joints`` in that order, None when a joint or value is missing."""
    where = dict(zip(names, values)) if len(names) == len(values) else {}
    if not all(j in where for j in joints):
        return None
    return np.array([where[j] for j in joints], float)


def check_driver(robot: str, limits: Limits, listen_s: float = 3.0,
                 left_ns: str = topics.LEFT_CAMERA_NAMESPACE,
                 right_ns: str = topics.RIGHT_CAMERA_NAMESPACE) -> list[Check]:
    """Attach to the driver on this ROS domain, run the phases, return the checks."""
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = DriverChecker(robot, left_ns, right_ns, context=context)
        try:
            return CheckRun(node, limits, listen_s).run()
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
