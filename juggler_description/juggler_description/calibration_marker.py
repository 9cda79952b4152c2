"""The camera-calibration marker: a bright sphere resting on the striker's face centre. No ROS.

For ``juggler calibrate cameras``: a marker whose position on the striker is designed (here: a
sphere of radius ``MARKER_RADIUS`` touching the face at its centre, so its centre is the face
centre plus the radius along the face normal) is where forward kinematics of the joint states says
it is, and each camera sees it as a round blob. The robot files carry it as the site
``calibration_marker`` (a test checks the two agree); on a real rig it is an LED ball mounted
there, switched on for the calibration and off for juggling.
"""

from __future__ import annotations

import numpy as np

from juggler_description.striker_surface import striker_model

Array = np.ndarray

#: m: the marker sphere's radius (15 mm: a disc of ~3 px radius at 3.5 m and fx 700 px)
MARKER_RADIUS = 0.015
#: the MJCF site's name in both robot files
MARKER_SITE = 'calibration_marker'


def marker_position(robot: str, q: Array) -> Array:
    """World position (m) of the marker's centre at joint positions ``q`` (the robot's actuated
    joints, datasheet order), by forward kinematics of the controller's datasheet."""
    face = striker_model(robot).surface(np.asarray(q, dtype=float))
    return face.point + MARKER_RADIUS * face.normal


def marker_normal(robot: str, q: Array) -> Array:
    """The striker face's normal at ``q``: the marker is seen well only from this side."""
    return striker_model(robot).surface(np.asarray(q, dtype=float)).normal


__all__ = ['MARKER_RADIUS', 'MARKER_SITE', 'marker_normal', 'marker_position']
