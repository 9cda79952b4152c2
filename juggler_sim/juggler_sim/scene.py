"""Scene assembly: robot MJCF + ping-pong balls + stereo cameras -> one MuJoCo model (no ROS).

The robot itself (links, joints, motors, geoms, the ``home`` keyframe) is its MJCF file in
juggler_description; the world around it (floor, wall, physics options, rendering) is this
package's scene file ``models/<robot>_scene.xml``, which includes the robot file. The other
robot-specific facts (joint/actuator names, the striking geom, where a ball starts, the default
stereo rig) live in one :class:`RobotDescription`; everything else here is robot-agnostic, so a
second arm (the 6-DOF wall-juggling arm) plugs in by adding one description to :data:`ROBOTS`
(:data:`WALL_ARM`).

Contact model (measured in ``test/test_restitution.py``)
--------------------------------------------------------
MuJoCo's default soft contact does not bounce. A bounce with coefficient of restitution ``e`` is
obtained with a *direct* ``solref = (-k, -b)`` with stiffness ``k = 0`` and damping
``b = (1 + e) / h`` (``h`` = timestep), and a flat impedance ``solimp = (0.995, 0.995, 0.001)``:
MuJoCo's reference acceleration ``aref = -b v_n`` then reverses the normal relative velocity to
``-e v_n`` within the single step in which the contact appears, and a separating contact is
force-free. The striking geom (paddle, racket), the wall (if any) and the floor get ``priority 2``,
arm geoms ``priority 1``, balls ``0``: the higher-priority geom's parameters decide each ball
contact. Ball-ball contacts (equal priority) use the balls' own parameters.

MJCF conventions the scene and robot files follow
--------------------------------------------------
* world frame = robot base frame, z up; the scene has a floor geom and sets the physics timestep
  in ``<option>``; the robot file has a ``home`` keyframe (the pose the world starts in);
* geoms that balls can hit: ``contype=2 conaffinity=0`` and ``priority >= 1`` (the striking geom,
  the wall and the floor ``priority 2``);
* torque actuators (``motor``, gear 1) with ``ctrlrange`` = torque limits, one per joint;
* everything matte black with no emission (only the balls may be bright for the cameras).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

# stereo_rig picks the headless GL backend (MUJOCO_GL) before anything imports mujoco
from .stereo_rig import StereoConfig, add_stereo_cameras, configure_black_visuals  # isort: skip

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from juggler_description.robot_models import robot_model_path  # noqa: E402
from juggler_sim.robots import (  # noqa: E402, F401  (re-exported)
    BUEHGLER,
    MODELS_DIR,
    ROBOTS,
    WALL_ARM,
    RobotDescription,
    get_robot,
)

#: ping-pong ball (ITTF 40 mm, 2.7 g), a thin shell: I = 2/3 m r^2
BALL_RADIUS = 0.02
BALL_MASS = 0.0027
BALL_INERTIA = 2.0 / 3.0 * BALL_MASS * BALL_RADIUS ** 2

#: flat impedance used for every bouncing contact (see module docstring)
BOUNCE_SOLIMP = (0.995, 0.995, 0.001, 0.5, 2.0)

#: where ball i waits while out of play: far from everything, one metre apart, no contacts, no
#: gravity (see SimWorld.park_ball). Rendering hides parked balls.
PARK_ORIGIN = np.array([40.0, 40.0, 0.0])
PARK_SPACING = 1.0


@dataclass(frozen=True)
class SceneOptions:
    """Options of the assembled scene.

    Attributes:
        robot: robot name or description.
        n_balls: number of balls ``ball0..ball{n-1}`` (all start parked; the world spawns them).
        alpha: coefficient of restitution of the striker (paddle) contact, eq. (3).
        floor_restitution: coefficient of restitution of ball-floor contacts.
        ball_restitution: coefficient of restitution of ball-ball contacts.
        wall_restitution: coefficient of restitution of ball-wall contacts (robots with a wall;
            0.91 is Nakashima et al.'s e_w).
        timestep: physics step (s); ``None`` keeps the robot file's (1 ms for the Buehgler arm).
        stereo: stereo rig; ``None`` takes the robot's default.
        cameras: add the stereo cameras to the model.
    """

    robot: str | RobotDescription = 'buehgler'
    n_balls: int = 1
    alpha: float = 0.8
    floor_restitution: float = 0.7
    ball_restitution: float = 0.8
    wall_restitution: float = 0.91
    timestep: float | None = None
    stereo: StereoConfig | None = None
    cameras: bool = True

    @property
    def robot_description(self) -> RobotDescription:
        return get_robot(self.robot)

    @property
    def stereo_config(self) -> StereoConfig:
        return self.stereo if self.stereo is not None else self.robot_description.stereo

    def with_(self, **changes) -> 'SceneOptions':
        """Copy with some fields changed."""
        return replace(self, **changes)


def bounce_solref(restitution: float, timestep: float) -> tuple[float, float]:
    """Direct ``solref`` that gives coefficient of restitution ``restitution`` (see module doc)."""
    if not 0.0 <= restitution <= 1.0:
        raise ValueError(f'restitution must be in [0, 1], got {restitution}')
    return (0.0, -(1.0 + restitution) / timestep)


def park_position(ball_id: int) -> np.ndarray:
    """Position of ball ``ball_id`` while it is parked out of play (m, world)."""
    return PARK_ORIGIN + np.array([PARK_SPACING * ball_id, 0.0, 0.0])


def ball_name(ball_id: int) -> str:
    """Body, joint and geom name of ball ``ball_id``."""
    return f'ball{ball_id}'


def _set_bounce(geom, restitution: float, timestep: float) -> None:
    geom.solref = bounce_solref(restitution, timestep)
    geom.solimp = BOUNCE_SOLIMP


def build_spec(options: SceneOptions = SceneOptions()) -> mujoco.MjSpec:
    """Assemble the scene as an (uncompiled) ``MjSpec``."""
    robot = options.robot_description
    robot_file = robot_model_path(robot.name)
    spec = mujoco.MjSpec.from_file(str(robot.scene_file),
                                   include={robot_file.name: robot_file.read_bytes()})
    if options.timestep is not None:
        spec.option.timestep = options.timestep
    h = spec.option.timestep

    _set_bounce(spec.geom(robot.striker_geom), options.alpha, h)
    _set_bounce(spec.geom(robot.floor_geom), options.floor_restitution, h)
    if robot.wall_geom is not None:
        _set_bounce(spec.geom(robot.wall_geom), options.wall_restitution, h)

    # white and self-luminous: the cameras see white balls on black whatever the lighting
    spec.add_material(name='ball_white', rgba=[1, 1, 1, 1], emission=1.0,
                      specular=0.0, shininess=0.0, reflectance=0.0)
    for i in range(options.n_balls):
        name = ball_name(i)
        body = spec.worldbody.add_body(name=name, pos=park_position(i).tolist(), gravcomp=1.0)
        # explicit inertial: thin-shell ping-pong ball
        body.explicitinertial = True
        body.ipos = [0.0, 0.0, 0.0]
        body.iquat = [1.0, 0.0, 0.0, 0.0]
        body.mass = BALL_MASS
        body.inertia = [BALL_INERTIA] * 3
        body.add_freejoint(name=name)
        geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE,
                             size=[BALL_RADIUS, 0, 0], material='ball_white',
                             contype=1, conaffinity=3, priority=0, condim=1)
        _set_bounce(geom, options.ball_restitution, h)

    # parked balls are far away: pin the visual statistics to the robot's workspace so that the
    # OpenGL near/far planes (znear = map.znear * extent) stay sensible
    spec.stat.extent = 2.0
    spec.stat.center = [0.0, 0.0, 0.3]

    configure_black_visuals(spec)
    if options.cameras:
        add_stereo_cameras(spec, options.stereo_config)
    return spec


def build_model(options: SceneOptions = SceneOptions()) -> mujoco.MjModel:
    """Assemble and compile the scene."""
    return build_spec(options).compile()


def scene_xml(options: SceneOptions = SceneOptions()) -> str:
    """The assembled scene as MJCF text (for inspection and the MuJoCo viewer)."""
    spec = build_spec(options)
    spec.compile()
    return spec.to_xml()


__all__ = [
    'BALL_INERTIA', 'BALL_MASS', 'BALL_RADIUS', 'BOUNCE_SOLIMP', 'BUEHGLER', 'MODELS_DIR', 'ROBOTS',
    'RobotDescription', 'SceneOptions', 'ball_name', 'bounce_solref', 'build_model', 'build_spec',
    'get_robot', 'park_position', 'scene_xml', 'WALL_ARM',
]
