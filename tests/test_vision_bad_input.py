"""The stereo processor as a real process: bad input is counted and the node keeps running."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from graph_helpers import spin_until
from sensor_msgs.msg import CameraInfo, Image

from juggler_interfaces import qos
from juggler_interfaces.stamps import from_ns, to_ns
from juggler_msgs.msg import BallMeasurementArray

pytestmark = pytest.mark.integration

P_LEFT = [700.0, 0, 320, 0, 0, 700.0, 240, 0, 0, 0, 1, 0]
P_RIGHT = [700.0, 0, 320, -1400.0, 0, 700.0, 240, 0, 0, 0, 1, 0]
#: the stamp of the test's first bad frame; the warm-up frames come before it
FIRST_STAMP_NS = 10_000_000


def frame(stamp_ns: int, encoding: str = 'mono8', width: int = 640, p_left=P_LEFT):
    msgs = []
    for side, p in (('left', p_left), ('right', P_RIGHT)):
        info = CameraInfo(width=640, height=480, p=p)
        info.header.stamp = from_ns(stamp_ns)
        channels = 2 if encoding == 'yuv422' else 1
        img = Image(width=width, height=480, encoding=encoding, step=width * channels,
                    data=bytes(width * 480 * channels))
        img.header.stamp = from_ns(stamp_ns)
        msgs.append((side, img, info))
    return msgs


def test_bad_frames_are_counted_and_the_node_keeps_running(start_node, rclpy_node):
    proc = start_node('juggler_vision', 'stereo_processor', 'stereo_processor')
    node = rclpy_node
    pubs = {(side, kind): node.create_publisher(t, f'stereo/{side}/{name}', qos.SENSOR)
            for side in ('left', 'right')
            for kind, t, name in (('image', Image, 'image_raw'), ('info', CameraInfo,
                                                                  'camera_info'))}
    arrays: list[BallMeasurementArray] = []
    rejected: dict[str, str] = {}
    node.create_subscription(BallMeasurementArray, 'ball/measurements', arrays.append,
                             qos.SENSOR)

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith('stereo_processor'):
                rejected.update({v.key: v.value for v in status.values})

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, qos.EVENTS)
    assert spin_until(node, lambda: all(p.get_subscription_count() for p in pubs.values()), 20)

    def send(msgs, image=True):
        for side, img, info in msgs:
            if image:
                pubs[(side, 'image')].publish(img)
            pubs[(side, 'info')].publish(info)

    # The node's side of discovery: send good frames (stamps below the test's) until the
    # processor answers one; a frame it answers is one it hears.
    warm_up = iter(range(1_000, FIRST_STAMP_NS, 1_000))

    def answered() -> bool:
        if not arrays:
            send(frame(next(warm_up)))
        return bool(arrays)

    assert spin_until(node, answered, 20), 'the stereo processor never answered a frame'
    rejected.clear()

    send(frame(10_000_000, encoding='yuv422'))        # an encoding it cannot read
    send(frame(20_000_000, width=320))                # size differs from camera_info
    send(frame(30_000_000, p_left=[0.0] * 12))        # zero P
    send(frame(40_000_000), image=False)              # camera_info without images...
    send(frame(50_000_000))                           # ...abandoned once a later frame completes

    def tested() -> list[BallMeasurementArray]:
        return [a for a in arrays if to_ns(a.header.stamp) >= FIRST_STAMP_NS]

    assert spin_until(node, lambda: len(tested()) >= 4 and 'rejected/incomplete_frame' in rejected
                      and int(rejected.get('rejected/bad_frame', 0)) >= 2
                      and 'rejected/unsupported_encoding' in rejected, 20), \
        (len(tested()), rejected)
    assert proc.poll() is None, 'the processor died on bad input'
    assert int(rejected['rejected/bad_frame']) == 2
    assert int(rejected['rejected/unsupported_encoding']) == 1
    # a bad frame still yields its (empty, dropped) array; the good one is processed
    answers = tested()
    assert [a.frame_dropped for a in answers[:4]] == [True, True, True, False]
    assert to_ns(answers[3].header.stamp) == 50_000_000 and not answers[3].measurements
