"""The vision node's default extrinsic calibration is the simulator's default camera pose."""

import numpy as np

from juggler_interfaces.conversions import pose_matrix
from juggler_sim.scene import BUEHGLER
from juggler_sim.stereo_geometry import StereoGeometry
from juggler_vision.stereo_processor_node import DEFAULT_CAMERA_POSE


def test_processor_default_pose_is_the_simulated_left_camera():
    left = StereoGeometry(BUEHGLER.stereo).left
    t = pose_matrix(DEFAULT_CAMERA_POSE)
    np.testing.assert_allclose(t[:3, 3], left.position, atol=1e-6)
    np.testing.assert_allclose(t[:3, :3], left.R_world_optical, atol=1e-6)
