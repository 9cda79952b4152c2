"""ball_observer: ball measurements -> ball states at the control rate (section 2.3, eq. 2).

Subscribes ``ball/measurements`` (one array per camera frame, stamped with the exposure time);
publishes ``ball/states`` (BallStateTrajectory, one message per frame) with the state at every
control tick t_k = k / control_rate the frame decides, each ball predicted by the flight model
from its last measurement to the tick time (the vision latency correction), with covariance.
Impacts are detected by the tracker (the velocity jump) and the velocity is re-estimated; a track
unseen for ``max_unseen`` s is dropped, logged, and published once as LOST (in the first tick of
the next trajectory).

Lockstep: the states for tick t use only frames exposed at or before t - vision_delay, so they
are known as soon as a frame later than that has arrived (frames arrive in order, one per frame,
dropped ones included): each frame releases, in one trajectory message (a burst), the states of
every tick up to its stamp + vision_delay. The output does not depend on CPU load, and downstream
nodes wake, take and publish once a frame instead of once a tick (a wake-up and a message cost
more than the state; measured in docs/results.md).
An exposure notice (``exposure_topic``, default the left camera's camera_info, which the
simulated cameras publish as soon as they are triggered, before the pair is rendered) releases
the same ticks earlier: such a burst never uses the content of the frame that released it,
only the proof that no frame came between, and a notice of frame n with frame n-1's
measurements in is that proof. So the simulator can run on while a frame is rendered, measured
and observed (docs/results.md, issue 11). Notices must come one per frame, stamped at or before
the frame's stamp (synchronized cameras: equal; free-running: the left is the earlier); a frame
whose measurements arrive after ticks that should have used them were published is counted
``frames_after_their_ticks`` (a missed notice: the run is no longer deterministic).
Before the first frame, nothing is published: the scenarios start the simulator only when the whole
vision chain is matched (``wait_for_subscribers``). Real time: every frame is used as soon as it
arrives, and in the same way releases in one burst the states of the control ticks from now (one
tick back) to ``realtime_horizon`` ahead, on the simulator's tick grid (the phase of the newest
joint state; the epoch's grid without joint states); a later frame's burst supersedes the earlier
one's states of the same ticks. No timer: the graph downstream wakes once a frame, not once a
tick, exactly as in lockstep. The horizon must cover a frame period plus the spread of the
frames' latency (each burst starts at its own frame's arrival); a state beyond the next frame's
arrival is superseded unused (docs/results.md compares 35 ms with 22 ms).
Frames queued when one is taken (the node fell behind) are all fed to the tracker and one burst
is published, from the newest (counted ``frames_without_burst``).
A burst's first ``first_states`` ticks go out in a message of their own before the rest are
computed (juggler_interfaces.burst_sending): the law's reference for the torque loop's next tick
(in lockstep the one the simulator is about to wait for) need not wait for the whole burst.

Striker impact time (``striker_impact_time``, default on): the joint states are read in bulk
once a frame (a subscription on a helper node that no executor spins, drained with
``take_message``: no wake-up per tick) into a ring buffer, and an impact re-fit asks, through
the controller's forward kinematics of ``robot``'s striker (juggler_description.striker_surface),
when the pre-impact flight met the paddle / racket (or the wall): the post-impact velocity is
then fitted from a known impact point. Off, or with no joint states, the re-fit is vision-only.
The published states are carried through a contact the joint states predict (``predict_impacts``,
default on): eq. (3) at the touch instead of a ball flying on through the paddle until a
post-impact frame is in (vision_delay + up to a frame); in lockstep the striker is extrapolated
at constant joint velocity past the newest joint state (TrackerConfig.striker_horizon).
At such a contact, eq. (3) with ``restitution`` (the paddle / racket) or ``wall_restitution``
and the face's normal speed from the joint states predicts the post-impact normal speed: a
Gaussian prior of ``restitution_sigma`` on e (<= 0: none) next to the flat-prior hypotheses.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, JointState

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.burst_sending import first_parameter
from juggler_interfaces.cdr_views import CdrReader, JointStateView, view_or_reject
from juggler_interfaces.cdr_writers import ball_state_trajectory_bytes
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.parameters import describe as _d
from juggler_interfaces.pending import take_pending, unspun_reader
from juggler_interfaces.stamps import sec_to_ns, to_ns
from juggler_msgs.msg import BallMeasurementArray, BallState, BallStateTrajectory
from juggler_vision.ball_filter import FilterConfig
from juggler_vision.ball_observer import BallTracker, Measurement, TrackerConfig
from juggler_vision.striker_contact import BALL_RADIUS, StrikerContact

#: longest contact_duration accepted, s: a contact longer than a few frames is a ball at rest
MAX_CONTACT_DURATION = 0.02

class BallObserverNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('ball_observer', **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _d('deterministic: wait for frames')).value
        self.delay_ns = sec_to_ns(p('vision_delay', 0.02,
                                    _d('lockstep: frames used are this much older, s')).value)
        rate = p('control_rate', 500.0,
                 _d('ball-state rate, Hz: the control rate (lockstep: ticks k / control_rate, '
                    'as the simulator\'s)')).value
        self.tick_ns = int(round(1e9 / rate))
        self.horizon_ns = sec_to_ns(p('realtime_horizon', 0.022,
                                      _d('real time: each frame releases the states of the ticks '
                                         'up to this far ahead of its arrival, s')).value)
        self._grid_phase_ns = 0       # real time: the simulator's tick instants mod tick_ns
        # The core's time origin: 0 in lockstep; in real time the first stamp's whole second,
        # so the tracker's float seconds stay small (wall-clock stamps are ~1.8e9 s).
        self._epoch_ns: int | None = 0 if self.lockstep else None
        self.first_states = first_parameter(self, 'first_states', 'ticks\' states', 2)
        self.max_lead_ns = sec_to_ns(p('max_stamp_lead', 2.0, _d(
            'a frame stamped further ahead of this node\'s clock is refused, s (lockstep '
            'would otherwise release every tick up to its stamp)')).value)
        self.next_tick = 0            # lockstep: the next tick whose states are not yet queued
        notice_topic = p('exposure_topic', topics.LEFT_CAMERA_INFO, _d(
            'lockstep: a topic stamped at each exposure, before the frame\'s measurements (its '
            'stamps only are read); empty: each frame\'s measurements release its ticks')).value
        defaults, fdefaults = TrackerConfig(), FilterConfig()
        robot = p('robot', 'buehgler', _d('"buehgler" or "wall_arm": whose striker the joint '
                                           'states move')).value
        use_striker = p('striker_impact_time', True,
                        _d('impact time from the joint states and the striker kinematics')).value
        self.predict_impacts = p('predict_impacts', True,
                                 _d('carry published states through a predicted striker '
                                    'contact by eq. (3) (needs striker_impact_time)')).value
        radius = p('ball_radius', BALL_RADIUS, _d('ball radius, m')).value
        e_striker = p('restitution', 0.8, _d('eq. (3) e of the ball on the paddle / racket '
                                             '(prior on the post-impact normal speed)')).value
        e_wall = p('wall_restitution', 0.91, _d('eq. (3) e of the ball on the wall')).value
        e_sigma = p('restitution_sigma', fdefaults.restitution_sigma,
                    _d('standard deviation of the effective e; <= 0: no restitution prior')).value
        model = None
        if use_striker:
            from juggler_description.striker_surface import striker_model  # only when it is used
            model = striker_model(robot)
            # the surfaces' names as the contacts report them ('paddle' / 'racket', 'wall')
            striker = model.surface(np.zeros(len(model.joint_names))).name
            e_table = ((striker, e_striker), *((s.name, e_wall) for s in model.static))
            fdefaults = replace(fdefaults, restitution=e_table, restitution_sigma=e_sigma)
        self.tracker = BallTracker(TrackerConfig(
            max_unseen=p('max_unseen', defaults.max_unseen,
                         _d('a track unseen this long is dropped, s')).value,
            birth_hits=p('birth_hits', defaults.birth_hits,
                         _d('consistent frames before a track is reported')).value,
            filter=replace(fdefaults, accel_noise_density=p(
                'process_noise', fdefaults.accel_noise_density,
                _d('unmodelled acceleration density, m^2/s^3')).value,
                contact_duration=self._contact_duration(fdefaults.contact_duration))))

        self.contact: StrikerContact | None = None
        self._joints_node: Node | None = None
        if model is not None:
            self.joint_names = list(model.joint_names)
            self.contact = StrikerContact(
                model.surface, len(model.joint_names), model.static, radius
            )
            # Not spun by any executor: its reader's history (2 s) is drained once a frame, read
            # from the CDR bytes (juggler_interfaces.cdr_views: ~8 joint states a frame, each
            # ~0.1 ms as rclpy's message, on the way to the frame's states).
            self._joints_node, self._joints_sub = unspun_reader(
                self, 'joints', JointState, topics.JOINT_STATES, qos.SENSOR, raw=True)

        self.diag = NodeDiagnostics(self)
        # real time: where the frames' latency accumulates (in, and out with the burst)
        self.ages = (None if self.lockstep else
                     (self.diag.frame_age('measurements'), self.diag.frame_age('published')))
        self.pub = self.create_publisher(BallStateTrajectory, topics.BALL_STATES, qos.SENSOR)
        self._measurements_sub = self.create_subscription(
            BallMeasurementArray, topics.BALL_MEASUREMENTS, self._on_measurements, qos.SENSOR)
        self.frames: deque[BallMeasurementArray] = deque()
        # lockstep: exposures announced and not yet measured, and the newest frame stamp a
        # released burst relied on having (every frame before it in)
        self.notices: deque[int] = deque()
        self.first_notice: int | None = None   # notices after it all came (reliable, ordered)
        self.newest_notice = -1
        self.released_to = -1
        if self.lockstep and notice_topic:
            self._notice_sub = self.create_subscription(
                CameraInfo, notice_topic, self._on_notice, qos.SENSOR, raw=True)
        self._joints_pending: deque[JointStateView] = deque()  # taken, not yet in the history
        self.watermark = -1           # newest frame stamp received (ns)
        self.newest_joints = -1       # newest joint state in the striker history (ns)
        self.lost: list[conv.Ball] = []

    def _contact_duration(self, default: float) -> float:
        value = self.declare_parameter('contact_duration', default, _d(
            'the ball\'s velocity turns up to this long after the predicted touch (a real '
            'ball is in contact ~1 ms; the simulators resolve it within their 1 ms physics '
            'step), s')).value
        if not 0.0 < value <= MAX_CONTACT_DURATION:
            raise ValueError(f'contact_duration must be in (0, {MAX_CONTACT_DURATION}] s '
                             f'(a ball in contact with the striker), got {value!r}')
        return value

    # --- inputs -------------------------------------------------------------------------
    def _on_measurements(self, msg: BallMeasurementArray) -> None:
        if self.lockstep:
            if self._accept(msg):
                self._release()
            return
        # Real time: every frame queued is fed to the tracker, and one burst is published,
        # from the newest (a backlog's older bursts would be superseded before they count).
        now = self.get_clock().now().nanoseconds
        accepted = [m for m in (msg, *take_pending(self._measurements_sub)) if self._accept(m)]
        if not accepted:
            return
        for m in accepted:
            self.ages[0].at(now, to_ns(m.header.stamp))
        self.diag.count('frames_without_burst', len(accepted) - 1)
        stamp = to_ns(accepted[-1].header.stamp)
        self._feed(stamp)
        self._publish_burst(self.get_clock().now().nanoseconds)
        self.ages[1].at(self.get_clock().now().nanoseconds, stamp)

    def _on_notice(self, data: bytes) -> None:
        """Lockstep: an exposure's stamp, announced before its frame's measurements."""
        self.diag.count('in/exposure_notices')
        try:
            stamp = to_ns(CdrReader(data).time())
        except ValueError as exc:
            self.diag.reject('bad_exposure_notice', str(exc))
            return
        if stamp <= self.newest_notice:
            if stamp < self.newest_notice:
                self.diag.reject('out_of_order_notice', f'exposure notice {stamp * 1e-9:.4f} '
                                 f's after {self.newest_notice * 1e-9:.4f} s; expected '
                                 f'increasing stamps')
            return                   # (equal: a resend of a stalled tick)
        lead = stamp - self.get_clock().now().nanoseconds
        if lead > self.max_lead_ns:
            self.diag.reject('future_notice', f'exposure notice stamped {stamp * 1e-9:.4f} s, '
                             f'{lead * 1e-9:.3g} s ahead of the clock')
            return
        self.newest_notice = stamp
        if self.first_notice is None:
            self.first_notice = stamp
        if stamp > self.watermark:   # else its frame's measurements are in: nothing new
            self.notices.append(stamp)
            self._release()

    def _release(self) -> None:
        """Lockstep: publish the states of every tick now decided.

        Tick t uses the frames exposed at or before t - vision_delay; it is decided once a
        frame later than that is known (a measurement, or the notice of the next frame after
        the newest measurement: frames, and notices, arrive in order). No frame exists before
        time 0. Notices count from the first one received on: a notice sent before this node's
        reader matched is lost, so a frame before it may have come unannounced.
        """
        while self.notices and self.notices[0] <= self.watermark:
            self.notices.popleft()
        announced = self.first_notice is not None and self.watermark >= self.first_notice
        bound = self.notices[0] if self.notices and announced else self.watermark
        if bound < 0:
            return
        ticks = []
        while self.next_tick < bound + self.delay_ns:
            ticks.append(self.next_tick)
            self.next_tick += self.tick_ns
        self.released_to = max(self.released_to, bound)
        self._publish_split(ticks, feed=True)

    def _accept(self, msg: BallMeasurementArray) -> bool:
        """Count a frame in and buffer it, or refuse it (far ahead of the clock, or not after
        the newest frame)."""
        self.diag.count('in/ball_measurements')
        stamp = to_ns(msg.header.stamp)
        now = self.get_clock().now().nanoseconds
        if stamp > now + self.max_lead_ns:
            self.diag.reject('future_frame', f'frame stamped {stamp * 1e-9:.4f} s, '
                             f'{(stamp - now) * 1e-9:.3g} s ahead of the clock; expected at most '
                             f'{self.max_lead_ns * 1e-9:g} s ahead')
            return False
        if stamp <= self.watermark:
            self.diag.reject('out_of_order_frame', f'frame {stamp * 1e-9:.4f} s after frame '
                             f'{self.watermark * 1e-9:.4f} s; expected increasing stamps')
            return False
        if stamp < self.released_to:
            # published ticks should have used it: a notice of a frame between was missed
            self.diag.count('frames_after_their_ticks')
            self.get_logger().error(
                f'frame {stamp * 1e-9:.4f} s arrived after the states of ticks up to '
                f'{(self.released_to + self.delay_ns) * 1e-9:.4f} s were published without it '
                f'(an exposure notice missed?): this run is not deterministic')
        self.watermark = stamp
        self.frames.append(msg)
        return True

    # --- real time ---------------------------------------------------------------------
    def _publish_burst(self, now_ns: int) -> None:
        """The states of the ticks from one tick before ``now_ns`` to ``realtime_horizon`` on."""
        tick, phase = self.tick_ns, self._grid_phase_ns
        first = now_ns - tick
        t = first + (phase - first) % tick          # the first grid instant >= first
        ticks = []
        while t <= now_ns + self.horizon_ns:
            ticks.append(t)
            t += tick
        self._publish_split(ticks)

    # --- the striker's joint states -----------------------------------------------------
    def _drain_joint_states(self, until_ns: int | None = None) -> None:
        """Move the joint states received so far into the striker history; lockstep: only
        those stamped at or before ``until_ns`` (the frame being fed).

        In lockstep the joint states of the ticks after a frame arrive while the frame is on
        its way, more or fewer of them depending on the machine's timing; the published states
        (the striker extrapolated past the newest joint state, `predict_impacts`) must not
        depend on how many. Up to the frame's own stamp they are in: they are one hop from
        the simulator, the frame three (camera, processor).
        """
        limit = None                # newest stamp accepted: one clock read a drain
        for data in take_pending(self._joints_sub):
            msg = view_or_reject(JointStateView, data, self.diag, 'bad_joint_state')
            if msg is None:
                continue
            stamp = to_ns(msg.header.stamp)
            if limit is None:
                limit = self.get_clock().now().nanoseconds + self.max_lead_ns
            if stamp > limit:
                # refused here: queued, it would hold every later joint state back
                self.diag.reject('future_joint_state', f'joint state stamped '
                                 f'{stamp * 1e-9:.4f} s, more than {self.max_lead_ns * 1e-9:g}'
                                 f' s ahead of the clock')
                continue
            self._joints_pending.append(msg)
        pending = self._joints_pending
        while pending and (until_ns is None or to_ns(pending[0].header.stamp) <= until_ns):
            self._store_joints(pending.popleft())

    def _store_joints(self, msg: JointStateView) -> None:
        stamp = to_ns(msg.header.stamp)
        if stamp <= self.newest_joints:
            self.diag.reject('old_joint_state', f'joint state stamped {stamp * 1e-9:.4f} s; '
                             f'expected one after {self.newest_joints * 1e-9:.4f} s')
            return
        try:
            q = conv.joint_positions_from_msg(msg, self.joint_names)
        except ValueError as exc:
            self.diag.reject('bad_joint_state', str(exc))
            return
        self._grid_phase_ns = stamp % self.tick_ns
        self.newest_joints = stamp
        self.contact.add_joint_state(self._core_time(stamp), q)

    def destroy_node(self) -> None:
        if self._joints_node is not None:
            self._joints_node.destroy_node()
        super().destroy_node()

    # --- the observer -------------------------------------------------------------------
    def _core_time(self, stamp_ns: int) -> float:
        """A stamp as the tracker's seconds (since ``_epoch_ns``)."""
        if self._epoch_ns is None:
            self._epoch_ns = stamp_ns - stamp_ns % 1_000_000_000
        return (stamp_ns - self._epoch_ns) * 1e-9

    def _feed(self, until_ns: int) -> None:
        """Give the tracker every buffered frame exposed at or before ``until_ns``."""
        while self.frames and to_ns(self.frames[0].header.stamp) <= until_ns:
            msg = self.frames.popleft()
            stamp = to_ns(msg.header.stamp)
            if self.contact is not None:
                self._drain_joint_states(stamp if self.lockstep else None)
            t = self._core_time(stamp)
            if msg.frame_dropped:
                self.diag.count('frames_dropped')
            try:
                ms = conv.measurements_from_msg(msg)
            except ValueError as exc:
                self.diag.reject('bad_measurement', str(exc))
                ms = []
            left, right = to_ns(msg.left_stamp), to_ns(msg.right_stamp)
            exposures = (self._core_time(left), self._core_time(right)) \
                if left and right and left != right else None  # (unset stamps: one exposure)
            report = self.tracker.update(t, [Measurement(m.position, m.covariance, m.id,
                                                         m.velocity_sensitivity)
                                             for m in ms], self.contact, exposures)
            if report.rejected_frame:
                self.diag.reject('rejected_frame', report.rejected_frame)
            self.diag.count('frames')
            self.diag.count('impacts_detected', len(report.impacts))
            for track_id in report.born:
                self.get_logger().info(f'track {track_id} confirmed at {t:.3f} s')
            for track_id, reason in report.died:
                self.get_logger().info(f'track {track_id} dropped at {t:.3f} s: {reason}')
                # Published once as LOST (position and velocity zero: no estimate any more).
                self.lost.append(conv.Ball(track_id, np.zeros(3), np.zeros(3),
                                           status=BallState.STATUS_LOST))

    def _states_over(self, ticks_ns: list[int], feed: bool = False
                     ) -> list[tuple[int, list[conv.Ball]]]:
        """The balls at each tick of a burst (``feed``, lockstep: each tick's states use the
        frames exposed up to ``vision_delay`` before it, fed as the ticks come to them)."""
        out: list[tuple[int, list[conv.Ball]]] = []
        run: list[int] = []          # ticks since the last feed: one tracker.states_over
        for t in ticks_ns:
            if feed and self.frames and to_ns(self.frames[0].header.stamp) <= t - self.delay_ns:
                out += self._states_of(run)
                run = []
                self._feed(t - self.delay_ns)
            run.append(t)
        return out + self._states_of(run)

    def _states_of(self, ticks_ns: list[int]) -> list[tuple[int, list[conv.Ball]]]:
        """The balls at ticks with no frame fed between them (one eq. (2) carry and one striker
        contact search for all: BallTracker.states_over), and at the first tick those lost
        since the tick before (once, as LOST)."""
        if not ticks_ns:
            return []
        per_tick = self.tracker.states_over([self._core_time(t) for t in ticks_ns],
                                            self.contact if self.predict_impacts else None)
        epoch = self._epoch_ns       # (set by the first _core_time)
        out = [(t, [conv.Ball(s.id, s.position, s.velocity, s.covariance, int(s.status),
                              epoch + sec_to_ns(s.last_measurement_time)) for s in states])
               for t, states in zip(ticks_ns, per_tick)]
        out[0][1].extend(self.lost)
        self.lost = []
        return out

    def _publish_split(self, ticks_ns: list[int], feed: bool = False) -> None:
        """A burst's states: its first ``first_states`` ticks' in one message, then the rest's
        (the split ticks give the states one call would: BallTracker.states_over)."""
        k = self.first_states
        if 0 < k < len(ticks_ns):
            self._publish(self._states_over(ticks_ns[:k], feed))
            ticks_ns = ticks_ns[k:]
        self._publish(self._states_over(ticks_ns, feed))

    def _publish(self, ticks: list[tuple[int, list[conv.Ball]]]) -> None:
        """One burst: the states of its ticks in one message."""
        if not ticks:
            return
        # written as its CDR bytes (juggler_interfaces.cdr_writers: half the cost of a
        # refilled message's setters and serialization, on the way to the torque loop)
        self.pub.publish(ball_state_trajectory_bytes(ticks))
        self.diag.count('states_published', len(ticks))
        self.diag.count('trajectories_published')


NODE_CLASS = BallObserverNode


def main(args: list[str] | None = None) -> None:
    run_node(BallObserverNode, args)


if __name__ == '__main__':
    main()
