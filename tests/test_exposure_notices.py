"""The lockstep observer's exposure notices (ball_observer ``exposure_topic``), the shell in one
process with messages handed in directly: a notice releases the ticks its frame decides before
the frame's measurements arrive, and the states are bit for bit those the measurements alone
release; a notice after a gap (one sent before the reader matched) releases nothing it cannot
prove; a frame that comes after ticks that needed it is counted."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import CameraInfo

from juggler_interfaces import conversions as conv
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateTrajectory
from juggler_vision.ball_observer_node import BallObserverNode

FRAME_NS = 16_666_667      # 60 Hz
TICK_NS = 2_000_000        # 500 Hz
DELAY_NS = 20_000_000      # vision_delay


@pytest.fixture
def context(rclpy_node):
    """This test's context, on an isolated domain."""
    return rclpy_node.context


def _exposure(n: int) -> int:
    """Frame n's exposure: the first control tick at or after n / 60 s (as the simulator's)."""
    return -(-n * FRAME_NS // TICK_NS) * TICK_NS


def _frame(n: int) -> object:
    """Frame n of a ball thrown up from (0, 0.45, 0.3) m at 2.5 m/s, seen without noise."""
    t = _exposure(n) * 1e-9
    p = np.array([0.0, 0.45, 0.3 + 2.5 * t - 0.5 * 9.81 * t * t])
    m = conv.Measurement(p, 1e-6 * np.eye(3), (320.0, 240.0), (300.0, 240.0))
    return conv.measurement_array(_exposure(n), [m])


def _notice(n: int) -> bytes:
    info = CameraInfo()
    conv.set_stamp(info.header.stamp, _exposure(n))
    return serialize_message(info)


class Observer:
    """The node, its published bursts decoded: (stamp of each tick, its states)."""

    def __init__(self, context) -> None:
        self.node = BallObserverNode(context=context, parameter_overrides=[
            Parameter('striker_impact_time', value=False), Parameter('lockstep', value=True)])
        self.sent: list[bytes] = []
        self.node.pub.publish = self.sent.append

    def ticks(self) -> list[tuple[int, tuple]]:
        out = []
        for data in self.sent:
            for s in deserialize_message(data, BallStateTrajectory).states:
                out.append((to_ns(s.header.stamp), tuple(
                    (b.id, b.status, tuple(conv.xyz(b.position)), tuple(conv.xyz(b.velocity)),
                     tuple(b.covariance)) for b in s.balls)))
        return out

    def newest_tick(self) -> int:
        return self.ticks()[-1][0] if self.sent else -1


def test_a_notice_releases_the_same_states_earlier(context):
    alone, noticed = Observer(context), Observer(context)
    try:
        frames = 30
        noticed.node._on_notice(_notice(0))
        for n in range(frames):
            alone.node._on_measurements(_frame(n))
            noticed.node._on_measurements(_frame(n))
            noticed.node._on_notice(_notice(n + 1))
            # frame n + 1 is not measured yet, and its ticks are out
            assert noticed.newest_tick() == max(
                t for t in range(0, _exposure(n + 1) + DELAY_NS, TICK_NS))
            assert alone.newest_tick() < _exposure(n) + DELAY_NS <= noticed.newest_tick()
        alone.node._on_measurements(_frame(frames))     # releases what the last notice did
        assert noticed.ticks() == alone.ticks()
        assert len(alone.ticks()) > 200 and any(balls for _, balls in alone.ticks()[-50:])
        assert noticed.node.diag.counts['frames_after_their_ticks'] == 0
    finally:
        alone.node.destroy_node()
        noticed.node.destroy_node()


def test_notices_count_from_the_first_one_received_on(context):
    """Frame 0's notice was lost (sent before the reader matched): frame 1's notice cannot
    prove that no frame came before it, so only measurements release until frame 1's is in."""
    obs = Observer(context)
    try:
        obs.node._on_notice(_notice(1))
        assert obs.sent == []
        obs.node._on_measurements(_frame(0))
        assert obs.newest_tick() < DELAY_NS          # as frame 0 alone releases
        obs.node._on_notice(_notice(2))
        assert obs.newest_tick() < DELAY_NS
        obs.node._on_measurements(_frame(1))         # from here on, notices count
        assert obs.newest_tick() > _exposure(2) + DELAY_NS - 2 * TICK_NS
    finally:
        obs.node.destroy_node()


def test_a_notice_after_its_frames_measurements_is_no_news(context):
    """A driver may send camera_info after the images: a notice of a frame already measured
    announces nothing and is no error; the next one counts."""
    obs = Observer(context)
    try:
        obs.node._on_measurements(_frame(0))
        obs.node._on_notice(_notice(0))
        obs.node._on_measurements(_frame(1))
        released = obs.newest_tick()
        obs.node._on_notice(_notice(1))
        assert obs.newest_tick() == released and not obs.node.diag.rejected
        obs.node._on_notice(_notice(2))
        assert obs.newest_tick() > _exposure(2) + DELAY_NS - 2 * TICK_NS
    finally:
        obs.node.destroy_node()


def test_a_frame_after_the_ticks_that_needed_it_is_counted(context):
    obs = Observer(context)
    try:
        obs.node._on_notice(_notice(0))
        obs.node._on_measurements(_frame(0))
        obs.node._on_notice(_notice(0))              # a resend: nothing new
        obs.node._on_notice(_notice(2))              # frame 1's notice missed
        obs.node._on_measurements(_frame(1))
        assert obs.node.diag.counts['frames_after_their_ticks'] == 1
        obs.node._on_notice(_notice(1))              # older than the newest notice
        assert obs.node.diag.rejected['out_of_order_notice'] == 1
        obs.node._on_notice(b'\x00\x01\x00\x00\x01')  # no stamp in it
        assert obs.node.diag.rejected['bad_exposure_notice'] == 1
    finally:
        obs.node.destroy_node()


def test_the_processors_priors_are_the_trajectory_begun_by_the_exposure(rclpy_node):
    """The notice's burst (ticks after the exposure) may or may not be in when the pair is
    measured: the priors are the newest tick of the newest trajectory begun at or before the
    exposure, so they do not depend on which; a later one is kept for the next frame."""
    import time

    from juggler_interfaces import qos, topics
    from juggler_vision.stereo_processor_node import StereoProcessorNode
    node = StereoProcessorNode(context=rclpy_node.context)
    try:
        pub = rclpy_node.create_publisher(BallStateTrajectory, topics.BALL_STATES, qos.SENSOR)
        deadline = time.monotonic() + 20
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        ball = conv.Ball(0, np.array([0.0, 0.45, 0.5]), np.zeros(3))
        t0 = node.get_clock().now().nanoseconds      # (older than 2 s: refused as stale)
        for ticks in ((10, 12), (14, 16), (30, 32)):   # ms
            pub.publish(conv.ball_state_trajectory([(t0 + t * 1_000_000, [ball])
                                                    for t in ticks]))
        time.sleep(0.5)                                 # delivered to the unspun reader
        node._priors_at(t0 + 20_000_000)
        assert to_ns(node.priors.header.stamp) == t0 + 16_000_000
        node._priors_at(t0 + 34_000_000)
        assert to_ns(node.priors.header.stamp) == t0 + 32_000_000
        assert not node.diag.rejected
    finally:
        node.destroy_node()
