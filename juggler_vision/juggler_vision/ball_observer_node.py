"""ball_observer: ball measurements -> ball states at the control rate (section 2.3, eq. 2).

Subscribes ``ball/measurements`` (one array per camera frame, stamped with the exposure time)
and, in lockstep, ``joint_states`` as its tick (the control rate is the arm's state rate: one
ball-state array per joint state, so the law gets aligned pairs; ``/clock`` may come at a lower
rate); publishes ``ball/states`` for every control tick, each ball predicted by the
flight model from its last measurement to the tick time (the vision latency correction), with
covariance. Impacts are detected by the tracker (the velocity jump) and the velocity is
re-estimated; a track unseen for ``max_unseen`` s is dropped, logged, and published once as LOST.

Lockstep: the states for tick t use only frames exposed at or before t - vision_delay; the node
waits until a frame stamped later than that has arrived (frames arrive in order, one per frame,
dropped ones included), so the output does not depend on CPU load. Real time: every frame is used
as soon as it arrives and states are published on a timer at ``output_rate``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

import numpy as np
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.stamps import sec_to_ns, to_ns
from juggler_msgs.msg import BallMeasurementArray, BallState, BallStateArray
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from juggler_vision.ball_filter import FilterConfig
from juggler_vision.ball_observer import BallTracker, Measurement, TrackerConfig


def _d(text: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=text)


class BallObserverNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('ball_observer', **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _d('deterministic: wait for frames')).value
        self.delay_ns = sec_to_ns(p('vision_delay', 0.02,
                                    _d('lockstep: frames used are this much older, s')).value)
        rate = p('output_rate', 500.0, _d('real time: ball-state rate, Hz')).value
        defaults, fdefaults = TrackerConfig(), FilterConfig()
        self.tracker = BallTracker(TrackerConfig(
            max_unseen=p('max_unseen', defaults.max_unseen,
                         _d('a track unseen this long is dropped, s')).value,
            birth_hits=p('birth_hits', defaults.birth_hits,
                         _d('consistent frames before a track is reported')).value,
            filter=replace(fdefaults, accel_noise_density=p(
                'process_noise', fdefaults.accel_noise_density,
                _d('unmodelled acceleration density, m^2/s^3')).value)))

        self.diag = NodeDiagnostics(self)
        self.pub = self.create_publisher(BallStateArray, topics.BALL_STATES, qos.SENSOR)
        self.create_subscription(BallMeasurementArray, topics.BALL_MEASUREMENTS,
                                 self._on_measurements, qos.SENSOR)
        self.frames: deque[BallMeasurementArray] = deque()
        self.watermark = -1           # newest frame stamp received (ns)
        self.ticks: deque[int] = deque()
        self.lost: list[conv.Ball] = []
        if self.lockstep:
            self.create_subscription(JointState, topics.JOINT_STATES, self._on_tick, qos.SENSOR)
        else:
            self.create_timer(1.0 / rate, self._realtime_tick)

    # --- inputs -------------------------------------------------------------------------
    def _on_measurements(self, msg: BallMeasurementArray) -> None:
        stamp = to_ns(msg.header.stamp)
        if stamp <= self.watermark:
            self.diag.reject('out_of_order_frame', f'frame {stamp * 1e-9:.4f} s after frame '
                             f'{self.watermark * 1e-9:.4f} s; expected increasing stamps')
            return
        self.watermark = stamp
        self.frames.append(msg)
        if self.lockstep:
            self._drain_ticks()
        else:
            self._feed(stamp)

    def _on_tick(self, msg: JointState) -> None:
        self.ticks.append(to_ns(msg.header.stamp))
        self._drain_ticks()

    # --- lockstep -----------------------------------------------------------------------
    def _drain_ticks(self) -> None:
        while self.ticks:
            t = self.ticks[0]
            usable = t - self.delay_ns
            # No frame can exist before time 0; otherwise wait until a frame later than
            # `usable` proves every frame up to it is in. Until the first frame has arrived
            # at all, nothing is waited for: a camera that joined late (discovery) would
            # otherwise never deliver the frame the whole lockstep chain waits for.
            if usable >= 0 and 0 <= self.watermark <= usable:
                return
            self.ticks.popleft()
            self._feed(usable)
            self._publish(t)

    def _realtime_tick(self) -> None:
        self._publish(self.get_clock().now().nanoseconds)

    # --- the observer -------------------------------------------------------------------
    def _feed(self, until_ns: int) -> None:
        """Give the tracker every buffered frame exposed at or before ``until_ns``."""
        while self.frames and to_ns(self.frames[0].header.stamp) <= until_ns:
            msg = self.frames.popleft()
            t = to_ns(msg.header.stamp) * 1e-9
            if msg.frame_dropped:
                self.diag.count('frames_dropped')
            try:
                ms = conv.measurements_from_msg(msg)
            except ValueError as exc:
                self.diag.reject('bad_measurement', str(exc))
                ms = []
            report = self.tracker.update(t, [Measurement(m.position, m.covariance, m.id)
                                             for m in ms])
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

    def _publish(self, t_ns: int) -> None:
        balls = [conv.Ball(s.id, s.position, s.velocity, s.covariance, int(s.status),
                           sec_to_ns(s.last_measurement_time))
                 for s in self.tracker.states_at(t_ns * 1e-9)]
        balls += self.lost
        self.lost = []
        self.pub.publish(conv.ball_state_array(t_ns, balls))
        self.diag.count('states_published')


NODE_CLASS = BallObserverNode


def main(args: list[str] | None = None) -> None:
    run_node(BallObserverNode, args)


if __name__ == '__main__':
    main()
