"""The stereo processor as a real process fed what a pair of real camera drivers sends.

Two free-running cameras in their own namespaces (/cam0, /cam1, as camera_ros or spinnaker nodes
would publish), Bayer images through a distorting lens (plumb_bob in camera_info), the right
exposure 3 ms after the left: the node must pair them, read the Bayer images, undistort the
centroids, stamp the array with both exposures and give the observer the velocity sensitivity
that removes the ball's motion between them.
"""

from __future__ import annotations

import numpy as np
import pytest
from graph_helpers import spin_until
from sensor_msgs.msg import CameraInfo, Image

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos
from juggler_interfaces.stamps import from_ns, to_ns
from juggler_msgs.msg import BallMeasurementArray
from juggler_vision.image_encoding import mosaic
from juggler_vision.lens_distortion import LensModel
from juggler_vision.stereo_processor_node import DEFAULT_CAMERA_POSE
from juggler_vision.synthetic import render_discs
from juggler_vision.triangulation import StereoRig

pytestmark = pytest.mark.integration

K = [610.0, 0.0, 322.5, 0.0, 608.0, 241.0, 0.0, 0.0, 1.0]
D = [-0.28, 0.09, 0.0012, -0.0008, -0.012]
P = {'left': [600.0, 0, 319.5, 0, 0, 600.0, 239.5, 0, 0, 0, 1, 0],
     'right': [600.0, 0, 319.5, -120.0, 0, 600.0, 239.5, 0, 0, 0, 1, 0]}
OFFSET_NS = 3_000_000
PERIOD_NS = 16_666_667


def _messages(side: str, stamp_ns: int, uv, radius: float) -> tuple[Image, CameraInfo]:
    lens = LensModel(K, D, np.eye(3).ravel(), P[side], 'plumb_bob')
    grey = render_discs([uv], [radius], lens=lens)
    orange = np.stack([grey, (grey * 0.55).astype(np.uint8), np.zeros_like(grey)], axis=-1)
    raw = mosaic(orange, 'rggb')
    img = Image(width=640, height=480, encoding='bayer_rggb8', step=640, data=raw.tobytes())
    info = CameraInfo(width=640, height=480, distortion_model='plumb_bob', d=D, k=K,
                      r=list(np.eye(3).ravel()), p=P[side])
    img.header.stamp = info.header.stamp = from_ns(stamp_ns)
    img.header.frame_id = info.header.frame_id = f'stereo_{side}_optical'
    return img, info


def test_free_running_bayer_cameras_with_distortion(start_node, rclpy_node):
    start_node('juggler_vision', 'stereo_processor', 'stereo_processor',
               {'left_namespace': '/cam0', 'right_namespace': '/cam1', 'pair_tolerance': 0.005,
                'camera_pose': DEFAULT_CAMERA_POSE})
    node = rclpy_node
    pubs = {(side, kind): node.create_publisher(t, f'/{ns}/{name}', qos.SENSOR)
            for side, ns in (('left', 'cam0'), ('right', 'cam1'))
            for kind, t, name in (('image', Image, 'image_raw'),
                                  ('info', CameraInfo, 'camera_info'))}
    arrays: list[BallMeasurementArray] = []
    node.create_subscription(BallMeasurementArray, 'ball/measurements', arrays.append,
                             qos.SENSOR)
    assert spin_until(node, lambda: all(p.get_subscription_count() for p in pubs.values()), 20)
    spin_until(node, lambda: False, 1.0)

    pose = conv.pose_matrix(DEFAULT_CAMERA_POSE)
    rig = StereoRig(np.array(P['left']), np.array(P['right']), pose)
    # a ball 2.2 m in front of the left camera, off-axis (where the lens bends most), moving fast
    # sideways in the image (along the baseline): the exposure offset shows in the depth
    x0 = pose[:3, 3] + pose[:3, :3] @ np.array([-0.45, -0.35, 2.2])
    v = pose[:3, :3] @ np.array([2.0, 0.5, 0.0])
    truth = {}
    for k in range(6):
        t_left = 1_000_000_000 + k * PERIOD_NS
        stamps = {'left': t_left, 'right': t_left + OFFSET_NS}
        t_mid = (stamps['left'] + stamps['right']) // 2
        truth[t_mid] = x0 + v * (t_mid - 1_000_000_000) * 1e-9
        for side, pmat in (('left', rig.p_left), ('right', rig.p_right)):
            x = x0 + v * (stamps[side] - 1_000_000_000) * 1e-9
            h = pmat[:, :3] @ x + pmat[:, 3]
            img, info = _messages(side, stamps[side], (h[0] / h[2], h[1] / h[2]),
                                  600.0 * 0.02 / h[2])
            pubs[(side, 'info')].publish(info)
            pubs[(side, 'image')].publish(img)
        spin_until(node, lambda: False, 0.05)
    assert spin_until(node, lambda: len(arrays) >= 6, 20), len(arrays)
    errors, raw_errors = [], []
    for a in arrays:
        t_mid = to_ns(a.header.stamp)
        assert to_ns(a.left_stamp) + OFFSET_NS == to_ns(a.right_stamp)
        assert t_mid == (to_ns(a.left_stamp) + to_ns(a.right_stamp)) // 2
        assert len(a.measurements) == 1, a
        m = a.measurements[0]
        b = np.array(m.velocity_sensitivity).reshape(3, 3)
        position = conv.xyz(m.position)
        raw_errors.append(np.linalg.norm(position - truth[t_mid]))
        errors.append(np.linalg.norm(position - b @ v - truth[t_mid]))
    print(f'position error, median over {len(errors)} frames: {np.median(raw_errors) * 1e3:.1f} mm '
          f'as triangulated, {np.median(errors) * 1e3:.1f} mm with B v removed')
    # 120 px m of fx B at 2.2 m: 40 mm of depth per px of disparity, so the ~0.1-0.2 px centroid
    # error of a demosaiced, undistorted 5 px blob is ~5 mm; the 3 ms offset alone is ~75 mm
    assert max(errors) < 0.012, errors
    assert min(raw_errors) > 0.05, raw_errors
