"""torque_controller: tracks ``joint_reference`` with inverse dynamics + PD (section 2.4).

The datasheet's ``coulomb`` friction (N m per joint, from ``juggler calibrate arm``) is compensated
as a feedforward Fc tanh((qd_ref + coulomb_error_rate (q_ref - q)) / coulomb_smoothing) in every
mode but ``pd_only`` (``coulomb_friction``).

Subscribes ``joint_states`` and ``joint_reference`` (a JointReferenceTrajectory: the law's
points for the ticks of one camera frame, each stamped with its tick), publishes
``joint_torque_cmd`` stamped with the joint-state time it is for. The dynamic model is the
controller's own (``config/buehgler_arm.yaml``, ``config/wall_arm.yaml``), never the simulator's
internals.

``robot``: ``buehgler`` (3 joints) or ``wall_arm`` (joint1 joint2 joint3 joint5 joint6; J4 is
locked). ``control_space``: ``joint`` (computed torque on the joint reference, both arms) or
``task`` (wall arm only, Nakashima et al. eq. 8: the joint reference becomes a racket-pose
reference by forward kinematics, x_d = h(q_ref), xd_d = J_R qd_ref, xdd_d = J_R qdd_ref +
Jdot_R qd_ref, tracked by the linearising compensator with PD on the racket pose). Torques clip
at the datasheet limits in every mode.

Lockstep: the command for t_k needs the joint state at t_k and the reference stamped t_k; the
node waits for both. References cannot exist before ``reference_delay`` (the law runs one
period ahead), so until then it holds the measured start position. ``reference_source: hold``
holds ``hold_position`` for good (bring-up, the drop scenario).

Real time: the reference stamped with the joint state's time if there is one (the observer
publishes each frame's states ahead on the tick grid, and a newer frame's reference of the same
tick replaces the older), else the newest one before it, carried on to the tick at its constant
acceleration (``extrapolate_reference``, counted ``extrapolated_reference``: a late frame must
not stop a swing). The references are taken in bulk at
each joint state from a reader no executor spins (no wake-up per reference; one for a tick
already commanded is counted ``late_reference``), and of the joint states queued when one is
taken only the newest is commanded (the rest counted ``joint_state_backlog_skipped``). A
reference older than ``reference_timeout`` is replaced by a hold of the current position (a
safe stop); a joint state older than ``state_timeout`` (checked by a steady-clock watchdog)
stops publishing, so the driver's own command timeout
zeroes the torque. A joint state already older than ``state_timeout`` when it arrives (by its
stamp against this node's clock: the driver's and this host's clocks must agree, as every
real-time stamp comparison here assumes) is taken but not commanded (counted
``stale_joint_state_skipped``): after a cut link the reliable stream delivers its backlog (up to
the SENSOR depth, 2 s), and commanding each of those states, every command already too old for
the driver, kept the arm stopped for seconds after the link was back (docs/results.md).
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.computed_torque import (
    DEFAULT_NATURAL_FREQUENCY,
    ComputedTorqueController,
    TrackingGains,
)
from juggler_control.coulomb_friction import (
    DEFAULT_COULOMB_ERROR_RATE,
    DEFAULT_COULOMB_SMOOTHING,
)
from juggler_control.racket_reference import JointReference as JointRef
from juggler_control.racket_reference import pose_reference
from juggler_control.reference_extrapolation import extrapolate_reference
from juggler_control.task_space_control import (
    TaskSpaceController,
    TaskSpaceGains,
    wall_arm_dynamics,
)
from juggler_description.buehgler_kinematics import load_arm_datasheet
from juggler_description.robot_models import home_pose
from juggler_description.wall_arm_kinematics import load_wall_arm
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.cdr_views import (
    JointReferenceTrajectoryView,
    JointReferenceView,
    JointStateView,
    view_or_reject,
)
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.frame_age import FrameAge
from juggler_interfaces.node_main import run_node
from juggler_interfaces.parameters import describe as _d
from juggler_interfaces.pending import take_pending, unspun_reader
from juggler_interfaces.reused_messages import TorqueCommandOut
from juggler_interfaces.stamps import sec_to_ns, to_ns
from juggler_msgs.msg import JointReference, JointReferenceTrajectory, JointTorqueCommand


class TorqueControllerNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('torque_controller', **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _d('wait for joint state and reference')).value
        datasheet = p('datasheet', '', _d('arm datasheet YAML ("" = packaged, per robot)')).value
        self.pd_only = p('pd_only', False, _d('PD + gravity only, no inverse dynamics')).value
        robot = p('robot', 'buehgler', _d('"buehgler" or "wall_arm"')).value
        space = p('control_space', 'joint', _d('"joint" or "task" (racket pose, wall_arm)')).value
        self.source = p('reference_source', 'topic', _d('"topic" or "hold"')).value
        self.hold = np.asarray(p('hold_position', [0.0], _d('held joint positions, rad')).value)
        self.reference_delay_ns = sec_to_ns(p(
            'reference_delay', 0.002, _d('law lead: no reference exists before this, s')).value)
        self.reference_timeout_ns = sec_to_ns(p(
            'reference_timeout', 0.05, _d('real time: older reference -> hold, s')).value)
        self.extrapolate = p('extrapolate_reference', True, _d(
            'real time: past the newest reference (a late frame), track it carried on at its '
            'constant acceleration (false: its position, velocity and acceleration as they '
            'are)')).value
        self.state_timeout = p('state_timeout', 0.05,
                               _d('real time: no joint state for this long -> stop, s')).value
        self.state_timeout_ns = sec_to_ns(self.state_timeout)
        self.coulomb_smoothing = p('coulomb_smoothing', DEFAULT_COULOMB_SMOOTHING, _d(
            'the datasheet\'s Coulomb friction Fc is compensated as Fc tanh(v / this), '
            'rad/s')).value
        self.coulomb_error_rate = p('coulomb_error_rate', DEFAULT_COULOMB_ERROR_RATE, _d(
            'lambda of the Coulomb compensation\'s v = qd_ref + lambda (q_ref - q), 1/s '
            '(0: the reference velocity alone)')).value
        if self.source not in ('topic', 'hold'):
            raise ValueError(f'reference_source must be "topic" or "hold", got {self.source!r}')

        if robot == 'wall_arm':
            self._make_wall_arm_controller(datasheet, space)
        elif robot == 'buehgler' and space == 'joint':
            defaults = TrackingGains()
            kp = p('kp', list(defaults.kp), _d('position gains, 1/s^2 (per joint)')).value
            kd = p('kd', list(defaults.kd), _d('velocity gains, 1/s (per joint)')).value
            sheet = load_arm_datasheet(datasheet or None)
            self.joint_names = list(sheet.joints.names)
            self.controller = ComputedTorqueController(
                ArmDynamics(sheet), sheet.joints, TrackingGains(kp=tuple(kp), kd=tuple(kd)),
                coulomb=np.array(sheet.joints.coulomb), coulomb_smoothing=self.coulomb_smoothing,
                coulomb_error_rate=self.coulomb_error_rate)
            self._torque = lambda q, qd, ref: self.controller.torque(q, qd, *ref,
                                                                     pd_only=self.pd_only)
        else:
            raise ValueError(f'robot must be "buehgler" (control_space "joint") or "wall_arm" '
                             f'("joint" or "task"), got robot {robot!r}, control_space {space!r}')
        if self.source == 'hold' and self.hold.size != len(self.joint_names):
            raise ValueError(f'hold_position needs {len(self.joint_names)} values, '
                             f'got {self.hold.size}')

        self.diag = NodeDiagnostics(self)
        self.latency = FrameAge()      # the first command of each frame: the latency
        self.diag.add_gauge('exposure_to_torque_ms', self.latency.summary)
        # real time: where the frames' latency accumulates, up to here
        self.reference_age = None if self.lockstep else self.diag.frame_age('reference')
        self.commander_id = self.get_fully_qualified_name()
        self.cmd_pub = self.create_publisher(JointTorqueCommand, topics.JOINT_TORQUE_CMD,
                                             qos.COMMAND)
        # refilled per tick; header.frame_id is the hardware boundary's commander check
        self._cmd_out = TorqueCommandOut(self.joint_names, self.commander_id)
        # Both inputs are read from their CDR bytes (juggler_interfaces.cdr_views: no message
        # built in Python per tick, the cheaper take).
        self._state_sub = self.create_subscription(JointState, topics.JOINT_STATES,
                                                   self._on_state, qos.SENSOR, raw=True)
        self._reference_node: Node | None = None
        if self.lockstep:   # the command for a tick may wait for its reference: it must wake us
            self.create_subscription(JointReferenceTrajectory, topics.JOINT_REFERENCE,
                                     self._on_reference_bytes, qos.COMMAND, raw=True)
        else:
            # Real time: a reference is needed only at the next control tick, so they are taken
            # in bulk at each joint state from a reader no executor spins: no wake-up for each
            # of the law's trajectories.
            self._reference_node, self._reference_sub = unspun_reader(
                self, 'references', JointReferenceTrajectory, topics.JOINT_REFERENCE,
                qos.COMMAND, raw=True)
        self.references: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.exposures: dict[int, int] = {}      # reference stamp -> its source_exposure (ns)
        self.pending: tuple[int, np.ndarray, np.ndarray] | None = None
        self.start_q: np.ndarray | None = None
        self._last_state_wall = time.monotonic()
        if not self.lockstep:
            self.create_timer(self.state_timeout, self._watchdog,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.stopped = False
        self.newest_state = -1          # stamp of the newest joint state taken
        self.newest_commanded = -1      # stamp of the newest command sent
        self._clock_ns = -1             # the newest reading of this node's clock (ns)
        self.max_lead_ns = sec_to_ns(self.declare_parameter('max_stamp_lead', 2.0, _d(
            'an input stamped further ahead of this node\'s clock is refused, s')).value)

    def _make_wall_arm_controller(self, datasheet: str, space: str) -> None:
        """The wall arm: eq. (8) on the racket pose ('task') or computed torque ('joint')."""
        p = self.declare_parameter
        arm = load_wall_arm(datasheet or None)
        self.joint_names = list(arm.names)
        if space == 'task':
            defaults = TaskSpaceGains()
            kp = p('kp', list(defaults.kp), _d('racket pose gains [x y z thRx thRy], 1/s^2')).value
            kd = p('kd', list(defaults.kd), _d('racket pose gains [x y z thRx thRy], 1/s')).value
            self.controller = TaskSpaceController(arm, TaskSpaceGains(np.asarray(kp, float),
                                                                      np.asarray(kd, float)),
                                                  self.coulomb_smoothing,
                                                  self.coulomb_error_rate)

            def torque(q: np.ndarray, qd: np.ndarray, ref: tuple) -> np.ndarray:
                pose = pose_reference(JointRef(*ref), arm)
                return self.controller.torque(q, qd, pose.x, pose.xd, pose.xdd)
            self._torque = torque
        elif space == 'joint':
            w = DEFAULT_NATURAL_FREQUENCY
            kp = p('kp', [w * w] * 5, _d('position gains, 1/s^2 (per joint)')).value
            kd = p('kd', [2.0 * w] * 5, _d('velocity gains, 1/s (per joint)')).value
            self.controller = ComputedTorqueController(
                wall_arm_dynamics(arm), arm, TrackingGains(kp=tuple(kp), kd=tuple(kd)),
                nominal_pose=np.array(home_pose('wall_arm')), coulomb=arm.coulomb,
                coulomb_smoothing=self.coulomb_smoothing,
                coulomb_error_rate=self.coulomb_error_rate)
            self._torque = lambda q, qd, ref: self.controller.torque(q, qd, *ref,
                                                                     pd_only=self.pd_only)
        else:
            raise ValueError(f'control_space must be "joint" or "task", got {space!r}')

    # --- inputs -------------------------------------------------------------------------
    def _on_reference_bytes(self, data: bytes) -> None:
        """A JointReferenceTrajectory's bytes: each point in order (lockstep: then the command
        its tick may have waited for)."""
        msg = view_or_reject(JointReferenceTrajectoryView, data, self.diag, 'bad_reference')
        if msg is None:
            return
        self.diag.count('in/joint_reference_trajectories')
        for point in msg.points:
            self._on_reference(point)
        if self.lockstep:   # real time commands at its joint states only
            self._try_command()

    def _on_state(self, msg: JointState | JointStateView | bytes) -> None:
        """A joint state (the message, its view, or its CDR bytes, decoded only if commanded)."""
        self.diag.count('in/joint_states')
        if not self.lockstep:
            # Real time: only the newest joint state is commanded (a command for an older tick
            # would come too late to matter); the backlog a busy moment left is skipped.
            backlog = take_pending(self._state_sub)
            if backlog:
                self.diag.count('in/joint_states', len(backlog))
                self.diag.count('joint_state_backlog_skipped', len(backlog))
                msg = backlog[-1]
            for ref in take_pending(self._reference_sub):
                self._on_reference_bytes(ref)
        if isinstance(msg, bytes):
            msg = view_or_reject(JointStateView, msg, self.diag, 'bad_joint_state')
            if msg is None:
                return
        try:
            q, qd = conv.joint_state_from_msg(msg, self.joint_names)
        except ValueError as exc:
            self.diag.reject('bad_joint_state', str(exc))
            return
        stamp = to_ns(msg.header.stamp)
        if self._refused_stamp(stamp, 'joint state', self.newest_state):
            return
        self.newest_state = stamp
        if not self.lockstep and \
                self._read_clock() - stamp > self.state_timeout_ns:
            self.diag.count('stale_joint_state_skipped')
            return
        self._last_state_wall = time.monotonic()
        self.stopped = False
        if self.start_q is None:
            self.start_q = q.copy()
        self.pending = (stamp, q, qd)
        self._try_command()

    def _on_reference(self, msg: JointReference | JointReferenceView) -> None:
        self.diag.count('in/joint_reference')
        try:
            ref = conv.reference_from_msg(msg, self.joint_names)
        except ValueError as exc:
            self.diag.reject('bad_reference', str(exc))
            return
        stamp = to_ns(msg.header.stamp)
        if not self.lockstep and 0 <= self.newest_commanded - stamp <= self.reference_timeout_ns:
            # Real time: an observer burst starts a tick before its frame's arrival, so its
            # first references are for ticks already commanded when they are taken: expected,
            # counted, not an error. (Older ones are refused as in lockstep.)
            self.diag.count('late_reference')
            return
        if self._refused_stamp(stamp, 'reference', self.newest_commanded):
            return
        exposure = to_ns(msg.source_exposure)
        if self.reference_age is not None and self.reference_age.is_new(exposure):
            self.reference_age.at(self.get_clock().now().nanoseconds, exposure)
        if stamp in self.references:
            if not self.lockstep and exposure > self.exposures[stamp]:
                # Real time: each frame's burst covers the ticks ahead, so a tick's reference
                # comes again from a newer frame, and that one is the better prediction.
                self.diag.count('superseded_reference')
            else:
                # Lockstep has one reference per tick; a second one (or, in real time, one from
                # no newer frame) is a repeat: the first one stands.
                self.diag.reject('repeated_reference', f'reference stamped {stamp * 1e-9:.4f} s '
                                 'arrived twice; expected one per tick, or in real time one from '
                                 'a newer frame (the first is kept)')
                return
        self.references[stamp] = ref
        self.exposures[stamp] = exposure

    def _read_clock(self) -> int:
        self._clock_ns = self.get_clock().now().nanoseconds
        return self._clock_ns

    def _refused_stamp(self, stamp: int, what: str, after: int) -> bool:
        """Refuse (count) an input stamped at or before ``after`` (a repeat, out of order, far
        past: the tick it was for is decided) or far ahead of the clock."""
        if stamp <= after:
            self.diag.reject(
                f"old_{what.replace(' ', '_')}",
                f"{what} stamped {stamp * 1e-9:.4f} s; expected one after {after * 1e-9:.4f} s",
            )
            return True
        # The clock is read only when the newest reading would refuse: this node's clock does
        # not run backwards, so an input within the lead of an earlier reading is within it
        # now (two clock reads a tick were ~5 % of the node's CPU, docs/results.md issue 11).
        if stamp - self._clock_ns > self.max_lead_ns:
            self._clock_ns = self.get_clock().now().nanoseconds
        lead = stamp - self._clock_ns
        if lead > self.max_lead_ns:
            self.diag.reject(f'future_{what.replace(" ", "_")}', f'{what} stamped '
                             f'{stamp * 1e-9:.4f} s, {lead * 1e-9:.3g} s ahead of the clock; '
                             f'expected at most {self.max_lead_ns * 1e-9:g} s')
            return True
        return False

    # --- the control law ----------------------------------------------------------------
    def _hold(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zero = np.zeros_like(q)
        return q, zero, zero

    def _reference_for(self, stamp: int, q: np.ndarray
                       ) -> tuple[int, tuple[np.ndarray, np.ndarray, np.ndarray]] | None:
        """(reference stamp or -1, reference) to track at ``stamp``; None: lockstep waits."""
        if self.source == 'hold':
            return -1, self._hold(self.hold)
        if self.lockstep:
            if stamp < self.reference_delay_ns:
                return -1, self._hold(self.start_q)
            ref = self.references.get(stamp)
            return None if ref is None else (stamp, ref)
        if stamp in self.references:
            return stamp, self.references[stamp]
        older = [s for s in self.references if s < stamp]
        if not older:
            self.diag.count('no_reference_hold')
            return -1, self._hold(q)
        newest = max(older)
        if stamp - newest > self.reference_timeout_ns:
            self.diag.count('stale_reference_hold')
            return -1, self._hold(q)
        if not self.extrapolate:
            self.diag.count('older_reference')
            return newest, self.references[newest]
        self.diag.count('extrapolated_reference')
        return newest, extrapolate_reference(self.references[newest], (stamp - newest) * 1e-9)

    def _try_command(self) -> None:
        if self.pending is None or self.stopped:
            return
        stamp, q, qd = self.pending
        chosen = self._reference_for(stamp, q)
        if chosen is None:
            return
        ref_stamp, ref = chosen
        self.pending = None
        self.newest_commanded = stamp
        tau = self._torque(q, qd, ref)
        exposure = self.exposures.get(ref_stamp, 0)
        self.latency.at(stamp, exposure)
        self.cmd_pub.publish(self._cmd_out.fill(stamp, tau, exposure))
        if not self.diag.counts['commands']:   # a (re)started controller says it is in charge
            self.get_logger().info(f'commanding: first torque command, for the joint state '
                                   f'stamped {stamp * 1e-9:.4f} s')
        self.diag.count('commands')
        # References before this stamp are consumed, but the one a late tick was carried on
        # from stays: the next tick may need it too (without it a frame late by more than one
        # tick fell back to a hold at the second tick).
        keep = ref_stamp if 0 <= ref_stamp < stamp else stamp
        for old in [s for s in self.references if s < keep]:
            del self.references[old]
            del self.exposures[old]

    def destroy_node(self) -> None:
        if self._reference_node is not None:
            self._reference_node.destroy_node()
        super().destroy_node()

    def _watchdog(self) -> None:
        if time.monotonic() - self._last_state_wall > self.state_timeout and not self.stopped:
            self.stopped = True
            self.diag.count('stale_joint_state_stop')
            self.get_logger().warn('no joint state for %.3f s: stopped commanding (safe stop)'
                                   % self.state_timeout, throttle_duration_sec=5.0)


NODE_CLASS = TorqueControllerNode


def main(args: list[str] | None = None) -> None:
    run_node(TorqueControllerNode, args)


if __name__ == '__main__':
    main()
