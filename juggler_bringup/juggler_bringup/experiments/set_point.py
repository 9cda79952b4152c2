"""Apex set points of the one-ball experiments, and where the paddle waits for a drop.

Set points are world z of the ball centre at the apex; the impact plane (ball centre at impact
on a level paddle) is z = 0.07. A new set point means a drop at rest from the apex point, with
the paddle level under it (initial_joint_positions from the inverse kinematics).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SCENARIO = 'one_ball'
#: world z of the ball centre at impact on a level paddle (surface z = 0.05 + ball radius)
IMPACT_PLANE_Z = 0.07
#: horizontal radii (m) of apex points used here: the paddle (s2 in [0.25, 0.65] m along its
#: axis, 0.12 m shoulder offset) meets a vertical ball there with >= 7 cm to spare
ANNULUS = (0.35, 0.55)


@dataclass(frozen=True)
class SetPoint:
    """Apex set point: (x, y) in the annulus and world z of the ball centre (m)."""

    x: float
    y: float
    z: float

    @property
    def xyz(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)

    @property
    def above_plane(self) -> float:
        return self.z - IMPACT_PLANE_Z

    def label(self) -> str:
        return f'({self.x:+.2f}, {self.y:+.2f}) h {self.above_plane:.2f}'

    def law_overrides(self) -> list[str]:
        return [f'mirror_law.apex_height={self.z}',
                f'mirror_law.apex_position=[{self.x}, {self.y}]']

    def drop_overrides(self) -> list[str]:
        """Ball at rest at the apex point; paddle level under it (the law's ready pose)."""
        q = ready_pose(self.x, self.y)
        return [f'juggler_sim.initial_balls=[{self.x}, {self.y}, {self.z}, 0.0, 0.0, 0.0]',
                f'juggler_sim.initial_joint_positions=[{q[0]}, {q[1]}, {q[2]}]']


DEFAULT_SET_POINT = SetPoint(0.0, 0.45, 0.62)


def ready_pose(x: float, y: float) -> list[float]:
    """Joint positions of the level paddle whose surface is under (x, y)."""
    from juggler_description.buehgler_kinematics import inverse_kinematics, load_arm_datasheet
    geometry = load_arm_datasheet(None).geometry
    q1, q2, _ = inverse_kinematics(np.array([x, y, geometry.dg]), 0.0, geometry)
    return [float(q1), float(q2), 0.0]


def random_annulus_point(rng: np.random.Generator) -> tuple[float, float]:
    """Uniform over the area of the annulus ANNULUS (any azimuth)."""
    r = math.sqrt(rng.uniform(ANNULUS[0] ** 2, ANNULUS[1] ** 2))
    azimuth = rng.uniform(-math.pi, math.pi)
    return r * math.cos(azimuth), r * math.sin(azimuth)
