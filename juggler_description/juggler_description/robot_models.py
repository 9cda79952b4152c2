"""The MJCF robot files and the poses they name (no ROS, no MuJoCo import).

Each arm is one MJCF file in ``models/``: its links, inertials, joints, motors, geoms and a
``home`` keyframe, the pose the arm starts in. The world around it (floor, wall, physics options,
rendering) is the simulator's scene, which includes the robot file (juggler_sim/scene.py).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent / 'models'

#: the arms described here, by name
ROBOT_NAMES = ('buehgler', 'wall_arm')

#: the keyframe every robot file names for its start pose
HOME_KEY = 'home'


def robot_model_path(robot: str) -> Path:
    """The MJCF robot file of ``robot`` ('buehgler' or 'wall_arm')."""
    if robot not in ROBOT_NAMES:
        raise ValueError(f'unknown robot {robot!r}: expected one of {ROBOT_NAMES}')
    return MODELS_DIR / f'{robot}.xml'


@lru_cache(maxsize=None)
def keyframe_qpos(robot: str, key: str = HOME_KEY) -> tuple[float, ...]:
    """The joint positions (rad) of keyframe ``key`` in the robot file, in joint order."""
    path = robot_model_path(robot)
    for element in ET.parse(path).getroot().iter('key'):
        if element.get('name') == key:
            return tuple(float(v) for v in element.get('qpos', '').split())
    raise ValueError(f'{path} has no keyframe named {key!r}')


def home_pose(robot: str) -> tuple[float, ...]:
    """The pose ``robot`` starts in: its MJCF ``home`` keyframe (rad, actuated joints in order)."""
    return keyframe_qpos(robot, HOME_KEY)


__all__ = ['HOME_KEY', 'MODELS_DIR', 'ROBOT_NAMES', 'home_pose', 'keyframe_qpos',
           'robot_model_path']
