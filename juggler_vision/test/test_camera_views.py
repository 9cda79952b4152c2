"""The processor's raw camera topics: views decode what a typed subscription would deliver, and
a camera_info is decoded again (its checks and the rig rebuilt) as soon as its bytes change."""

from __future__ import annotations

import time

import numpy as np
import pytest
import rclpy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import CameraInfo, Image

from juggler_interfaces.stamps import from_ns
from juggler_vision.camera_views import CameraInfoCache, ImageView
from juggler_vision.stereo_processor_node import StereoProcessorNode

P_LEFT = [700.0, 0, 320, 0, 0, 700.0, 240, 0, 0, 0, 1, 0]
P_RIGHT = [700.0, 0, 320, -1400.0, 0, 700.0, 240, 0, 0, 0, 1, 0]


def _info(stamp_ns: int, p=P_LEFT, d=(0.0,) * 5) -> CameraInfo:
    info = CameraInfo(width=640, height=480, p=p, distortion_model='plumb_bob', d=list(d))
    info.header.stamp = from_ns(stamp_ns)
    info.header.frame_id = 'left_optical'
    return info


def _image(stamp_ns: int, encoding: str = 'mono8', width: int = 640, bpp: int = 1,
           seed: int = 0) -> Image:
    data = np.random.default_rng(seed).integers(0, 256, width * bpp * 480, np.uint8)
    img = Image(width=width, height=480, encoding=encoding, step=width * bpp, data=data.tobytes(),
                is_bigendian=1 if encoding == 'mono16' else 0)
    img.header.stamp = from_ns(stamp_ns)
    img.header.frame_id = 'left_optical'
    return img


@pytest.mark.parametrize('encoding, width, bpp', [('mono8', 640, 1), ('mono16', 640, 2),
                                                  ('bgr8', 640, 3), ('mono8', 0, 1)])
def test_image_view_is_the_typed_message_with_data_in_place(encoding, width, bpp):
    msg = _image(123_456_789_012, encoding, width, bpp)
    data = serialize_message(msg)
    typed, view = deserialize_message(data, Image), ImageView(data)
    for field in ('height', 'width', 'encoding', 'is_bigendian', 'step'):
        assert getattr(view, field) == getattr(typed, field)
    assert (view.header.stamp.sec, view.header.stamp.nanosec, view.header.frame_id) == \
        (typed.header.stamp.sec, typed.header.stamp.nanosec, typed.header.frame_id)
    assert view.data.tobytes() == bytes(typed.data)
    assert view.data.base is data or view.data.size == 0     # the pixels are not copied


def test_truncated_image_bytes_raise():
    data = serialize_message(_image(1))
    with pytest.raises(ValueError, match='image data'):
        ImageView(data[:-10])
    with pytest.raises(ValueError):
        ImageView(data[:20])


def test_camera_info_cache_decodes_a_calibration_once_and_again_when_it_changes():
    cache = CameraInfoCache(lambda b: deserialize_message(b, CameraInfo))
    first = cache.view(serialize_message(_info(1_000)))
    second = cache.view(serialize_message(_info(2_000)))
    assert second.calibration is first.calibration and cache.decoded == 1
    assert (second.header.stamp.sec, second.header.stamp.nanosec) == (0, 2_000)
    assert second.header.frame_id == 'left_optical'
    assert list(second.p) == P_LEFT and second.width == 640
    assert second.distortion_model == 'plumb_bob'
    changed = cache.view(serialize_message(_info(3_000, d=(0.1, 0, 0, 0, 0))))
    assert changed.calibration is not first.calibration and cache.decoded == 2
    assert list(changed.d) == [0.1, 0, 0, 0, 0]
    assert cache.view(serialize_message(_info(4_000))).calibration is not first.calibration


def _publish_frame(node: StereoProcessorNode, stamp_ns: int, p_right=P_RIGHT) -> None:
    for side, p in (('left', P_LEFT), ('right', p_right)):
        node._take(side, 'info', serialize_message(_info(stamp_ns, p)))
        node._take(side, 'image', serialize_message(_image(stamp_ns)))


def test_processor_rebuilds_its_rig_and_rechecks_p_when_a_camera_info_changes():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = StereoProcessorNode(context=context)
    try:
        _publish_frame(node, 10_000_000)
        detector = node.detector
        assert detector.rig.fx_baseline == pytest.approx(1400.0)
        _publish_frame(node, 20_000_000)
        assert node.detector is detector                # unchanged: the rig stands
        baseline = [*P_RIGHT[:3], -2100.0, *P_RIGHT[4:]]
        _publish_frame(node, 30_000_000, baseline)
        assert node.detector is not detector
        assert node.detector.rig.fx_baseline == pytest.approx(2100.0)
        assert node.diag.rejected.get('bad_frame', 0) == 0
        _publish_frame(node, 40_000_000, [0.0] * 12)    # an uncalibrated right camera
        assert node.diag.rejected['bad_frame'] == 1
        node._take('left', 'image', b'\x00\x01\x00\x00garbage')
        assert node.diag.rejected['undecodable_camera_message'] == 1
        _publish_frame(node, time.time_ns() + 10**10)     # 10 s ahead of the node's clock
        assert node.diag.rejected['future_stamp'] == 4
        assert node.diag.counts['frames'] == 3
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
