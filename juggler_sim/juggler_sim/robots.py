"""The robots the hardware side knows, without MuJoCo: names, joints, striker, floor, stereo rig.

One :class:`RobotDescription` per arm (its scene file, joint and actuator names, striking geom,
where a ball starts, the default stereo rig). The MuJoCo scene (:mod:`juggler_sim.scene`) and
the numpy driver (:mod:`juggler_sim.rigid_body_world`) both read it, so this module imports
neither MuJoCo nor the GL backend. No ROS.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from juggler_description.robot_models import home_pose
from juggler_sim.stereo_geometry import StereoConfig

MODELS_DIR = Path(__file__).resolve().parent / 'models'


@dataclass(frozen=True)
class RobotDescription:
    """Everything robot-specific that the scene and the world need.

    Attributes:
        name: short name (``'buehgler'``).
        scene_file: the scene MJCF around the robot (conventions in this module's docstring);
            it includes the robot file as ``<name>.xml``.
        joint_names: actuated joints, in command order.
        actuator_names: the torque actuators, same order as ``joint_names``.
        striker_geom: the geom that bats the ball (paddle / racket); gets restitution ``alpha``.
        striker_body: the body carrying ``striker_geom``.
        floor_geom: the floor geom; gets the floor restitution.
        home_q: joint positions the world starts in (rad): the robot file's ``home`` keyframe.
        ball_start: default spawn position of ball 0 (m, world); ball i is offset by
            ``ball_spacing * i`` along x.
        ball_spacing: spawn offset between consecutive default ball positions (m).
        surface_categories: (geom name, impact category) pairs for the geoms that are not
            ``'arm'`` (``'paddle'``, ``'floor'``, later ``'wall'``). Balls are ``'ball'``, every
            other geom ``'arm'``. (A tuple, so that descriptions stay hashable.)
        stereo: default stereo rig looking at this robot's juggling volume.
        wall_geom: the wall geom (wall juggling), or ``None``; gets the wall restitution.
    """

    name: str
    scene_file: Path
    joint_names: tuple[str, ...]
    actuator_names: tuple[str, ...]
    striker_geom: str
    striker_body: str
    floor_geom: str
    home_q: tuple[float, ...]
    ball_start: tuple[float, float, float]
    ball_spacing: float
    surface_categories: tuple[tuple[str, str], ...]
    stereo: StereoConfig
    wall_geom: str | None = None


BUEHGLER = RobotDescription(
    name='buehgler',
    scene_file=MODELS_DIR / 'buehgler_scene.xml',
    joint_names=('joint1', 'joint2', 'joint3'),
    actuator_names=('joint1', 'joint2', 'joint3'),
    striker_geom='paddle',
    striker_body='link3',
    floor_geom='floor',
    home_q=home_pose('buehgler'),
    ball_start=(-0.45, 0.12, 0.60),
    ball_spacing=0.1,
    surface_categories=(('paddle', 'paddle'), ('floor', 'floor')),
    # juggling volume: cylinder r <= 0.66 m about the z axis, z in [dg - 0.1, dg + 1.0].
    # A 2 m off-axis baseline 3 m from the volume: depth noise ~4.5 mm per frame at 0.5 px
    # (0.8 m on-axis gave ~11 mm), lateral ~2 mm; the volume stays in both views.
    stereo=StereoConfig(baseline=2.0, off_axis=True),
)

WALL_ARM = RobotDescription(
    name='wall_arm',
    scene_file=MODELS_DIR / 'wall_arm_scene.xml',
    # joint 4 is a fixed weld in the MJCF (locked at 0): five actuated joints
    joint_names=('joint1', 'joint2', 'joint3', 'joint5', 'joint6'),
    actuator_names=('joint1', 'joint2', 'joint3', 'joint5', 'joint6'),
    striker_geom='racket',
    striker_body='racket',
    floor_geom='floor',
    home_q=home_pose('wall_arm'),
    ball_start=(0.65, -0.25, 0.70),
    ball_spacing=0.1,
    surface_categories=(('racket', 'racket'), ('wall', 'wall'), ('floor', 'floor')),
    # side view from -y: sees x in [0.4, 0.9], y in [-0.5, 0], z in [0.2, 1.25] (the wall-juggling
    # volume: racket workspace, flights up to the wall, apexes) with >= 38 px margin; both optical
    # centres in front of the wall plane (x < 0.9)
    stereo=StereoConfig(position=(0.45, -2.3, 0.9), target=(0.62, -0.25, 0.72)),
    wall_geom='wall',
)

#: robots known by name
ROBOTS: dict[str, RobotDescription] = {'buehgler': BUEHGLER, 'wall_arm': WALL_ARM}


def get_robot(robot: str | RobotDescription) -> RobotDescription:
    """Return the description for a robot name (or pass a description through)."""
    if isinstance(robot, RobotDescription):
        return robot
    try:
        return ROBOTS[robot]
    except KeyError:
        raise ValueError(f'unknown robot {robot!r}; known: {sorted(ROBOTS)}') from None




def floor_height(robot: str | RobotDescription) -> float:
    """World z of the floor plane: the ``pos`` of the scene file's floor geom (m)."""
    desc = get_robot(robot)
    for geom in ET.parse(desc.scene_file).getroot().iter('geom'):
        if geom.get('name') == desc.floor_geom:
            return float(geom.get('pos', '0 0 0').split()[2])
    raise ValueError(f'{desc.scene_file} has no geom named {desc.floor_geom!r}')
