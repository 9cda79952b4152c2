"""The striking face of each robot as a bounded plane, from joint positions (no ROS imports).

What a ball observer needs to know when the ball meets the striker: a point on the face, the
face's outward unit normal (towards the ball) and the face's in-plane extent. The ball's centre
touches the face when n . (b - c) = ball radius with b within the face's extent.

* Buehgler (Rizzi & Koditschek 1992, eqs. 4-5): the paddle surface is the plane x = dg of the
  gripper frame H(q); its normal is n(q) = H(q) e_x, its points p(q, s) = H(q) [dg s1 s2 1]^T
  with s2 in [paddle_s2_min, paddle_s2_max] (gripper z) and |s1| <= paddle_width / 2 (gripper y).
* Wall arm (Nakashima et al., eq. 2): the racket frame Sigma_R is the plate's mid-plane, z_R its
  face normal; the hitting face is thickness / 2 along z_R, a square of side `racket_side`.
* The wall (wall arm only): the fixed plane x = l (the paper's l, `wall_distance`), normal -x.

Only the controller's datasheets are used (config/*.yaml), never the simulator's model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from juggler_description import buehgler_kinematics as bk
from juggler_description import wall_arm_kinematics as wk

Array = np.ndarray


@dataclass(frozen=True)
class Surface:
    """A bounded plane: centre, unit normal (towards the ball), in-plane unit axes and half
    extents."""

    name: str
    point: Array  # (3,) centre of the face, world frame (m)
    normal: Array  # (3,)
    axes: Array  # (3, 2): columns span the face
    half_size: tuple[float, float]  # along each axis (m); inf for an unbounded plane

    def contains(self, b: Array, margin: float = 0.0) -> bool:
        """Whether b projects onto the face (extended by margin on every side)."""
        u = (np.asarray(b) - self.point) @ self.axes
        return (
            abs(float(u[0])) <= self.half_size[0] + margin
            and abs(float(u[1])) <= self.half_size[1] + margin
        )


def buehgler_paddle(q: Array, geom: bk.BuehglerGeometry | None = None) -> Surface:
    """The paddle face of eq. (5) at joint positions q: centre p(q, s2 mid), normal n(q)."""
    g = bk.default_datasheet().geometry if geom is None else geom
    r = bk.rotation(q)
    s2_mid = 0.5 * (g.paddle_s2_min + g.paddle_s2_max)
    # centre = origin + dg r[:, 0] + s2_mid r[:, 2], in floats in numpy's order (the same
    # numbers; the striker's contact search evaluates this at every control tick)
    (r00, _, r02), (r10, _, r12), (r20, _, r22) = r.tolist()
    o0, o1, o2 = bk.shoulder_origin(q, g).tolist()
    dg = g.dg
    centre = np.array([o0 + dg * r00 + s2_mid * r02, o1 + dg * r10 + s2_mid * r12,
                       o2 + dg * r20 + s2_mid * r22])
    half = (0.5 * g.paddle_width, 0.5 * (g.paddle_s2_max - g.paddle_s2_min))
    return Surface('paddle', centre, np.array([r00, r10, r20]), r[:, 1:].copy(), half)


def wall_arm_racket(q: Array, arm: wk.WallArm | None = None) -> Surface:
    """The racket's hitting face: Sigma_R's centre moved thickness / 2 along the normal z_R."""
    a = wk.default_wall_arm() if arm is None else arm
    r, p = wk.racket_frame(q, a)
    n = r[:, 2].copy()
    half = 0.5 * a.racket_side
    return Surface('racket', p + 0.5 * a.racket_thickness * n, n, r[:, :2].copy(), (half, half))


def wall(arm: wk.WallArm | None = None) -> Surface:
    """The wall x = l, facing the arm (normal -x), unbounded."""
    a = wk.default_wall_arm() if arm is None else arm
    axes = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    return Surface('wall', np.array([a.wall_distance, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]), axes,
                   (math.inf, math.inf))


@dataclass(frozen=True)
class StrikerModel:
    """A robot's moving striking face (from joint positions, in `joint_names` order) and its fixed
    surfaces."""

    robot: str
    joint_names: tuple[str, ...]
    surface: Callable[[Array], Surface]
    static: tuple[Surface, ...]


def striker_model(robot: str) -> StrikerModel:
    """The model of robot 'buehgler' or 'wall_arm' from its datasheet."""
    if robot == 'buehgler':
        names = bk.default_datasheet().joints.names
        return StrikerModel(robot, tuple(names), buehgler_paddle, ())
    if robot == 'wall_arm':
        arm = wk.default_wall_arm()
        return StrikerModel(robot, arm.names, lambda q: wall_arm_racket(q, arm), (wall(arm),))
    raise ValueError(f"unknown robot {robot!r}: expected 'buehgler' or 'wall_arm'")


__all__ = ['StrikerModel', 'Surface', 'buehgler_paddle', 'striker_model', 'wall', 'wall_arm_racket']
