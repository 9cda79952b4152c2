"""Render a recorded run to an MP4 a person can watch (``juggler analyze BAG --video FILE``).

Core module (no rclpy). The run is rebuilt from two topics of the bag, never from its images
(recordings may leave the cameras out):

* ``/joint_states`` (sensor_msgs/JointState): the arm; its joint names also tell which robot
  ran (:data:`juggler_sim.scene.ROBOTS`; the Buehgler arm has ``joint1..3``, the wall arm
  ``joint1, joint2, joint3, joint5, joint6``); the bag's ``custom_data`` (``robot``, or the
  ``scenario`` whose ``juggler_sim.robot`` parameter names it) decides when the names do not;
* ``/sim/ball_truth`` (BallStateArray): the balls in play; ``/sim/impacts`` (optional) feeds the
  strike / wall-hit / drop counters of the overlay.

The scene is :func:`juggler_sim.scene.build_spec` of that robot, recoloured for people (the
simulator's own scene is black on black so the stereo cameras see only the balls): grey arm, red
striker, orange ball, checkered floor, pale wall, a headlight and one overhead light, shadows off.
MuJoCo renders it offscreen (EGL, or OSMesa; :mod:`juggler_sim.stereo_rig` picks the backend before
``mujoco`` is imported) through a free camera whose direction is fixed per robot and whose
look-at point and distance frame everything the run visits (base, arm, striker, balls).

Frames are taken at ``fps`` per second of sim time (each shows the newest sample at or before
its time), and the MP4 plays at ``fps``: real time. OpenCV's ``mp4v`` (MPEG-4 part 2) is the
codec: the only MP4 encoder of the opencv-python-headless wheel that works here (its H.264 one
wants a V4L2 hardware device); desktop players decode it, browsers may want H.264.

Example::

    result = render_bag_video('runs/b1', 'runs/b1/run.mp4', fps=30, duration=10)
    print(result.frames, result.width, result.height)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

# picks MUJOCO_GL (EGL, else OSMesa) before mujoco is imported
from juggler_sim.gl_backend import select_gl_backend  # isort: skip

import cv2  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from rosbags.highlevel import AnyReader, AnyReaderError  # noqa: E402

from juggler_sim.scene import ROBOTS, RobotDescription, SceneOptions, build_spec  # noqa: E402

from .bag_analysis import IMPACTS_TOPIC, TRUTH_TOPIC, stamp_seconds  # noqa: E402
from .bag_metadata import METADATA_FILE, load_metadata  # noqa: E402
from .scoring import tally  # noqa: E402

__all__ = [
    'JOINT_STATES_TOPIC', 'RecordedRun', 'VideoCamera', 'VideoError', 'VideoResult', 'VIEWS',
    'detect_robot', 'frame_camera', 'read_run', 'render_bag_video', 'select_gl_backend',
]

JOINT_STATES_TOPIC = '/joint_states'

#: camera direction per robot: (azimuth, elevation) in degrees, MuJoCo's free-camera convention
#: (azimuth 90 looks along +y; negative elevation looks down). Azimuth ``None``: from the side of
#: the striker's mean direction from the base, a little in front of it (see _auto_azimuth).
VIEWS: dict[str, tuple[float | None, float]] = {
    # the Buehgler arm turns its paddle anywhere around joint 1: look across the paddle
    'buehgler': (None, -18.0),
    # from behind-left of the arm, so the wall (x = 0.9, facing -x) is seen at an angle
    'wall_arm': (65.0, -28.0),
}
#: auto azimuth: the view direction turned this far from the base -> striker direction
SIDE_VIEW_ANGLE = 120.0
#: balls farther than this from the base (m, horizontally) are not framed (a ball rolling away)
FRAME_RADIUS = 2.5
#: geoms (besides balls) left out of the framing: they are planes of unbounded extent
_UNFRAMED = ('floor', 'wall')


class VideoError(RuntimeError):
    """The bag cannot be rendered as asked; the message says why and what would help."""


@dataclass
class RecordedRun:
    """What the video needs from a bag, on the sim-time axis (header stamps, s).

    Attributes:
        robot: the robot that ran.
        joint_t: stamps of the joint states (N,), ascending.
        joint_q: joint positions (N, joints) in ``robot.joint_names`` order (rad).
        ball_t: stamps of the ground-truth ball arrays (M,), ascending.
        ball_p: ball centres (M, balls, 3) (m, world); NaN where a ball is not in play.
        impacts: (time, ball id, body) of every recorded impact, by time.
        custom_data: the bag's metadata ``custom_data``.
    """

    robot: RobotDescription
    joint_t: np.ndarray
    joint_q: np.ndarray
    ball_t: np.ndarray
    ball_p: np.ndarray
    impacts: list[tuple[float, int, str]] = field(default_factory=list)
    custom_data: dict[str, str] = field(default_factory=dict)

    @property
    def t_start(self) -> float:
        return float(min(self.joint_t[0], self.ball_t[0]) if self.ball_t.size else self.joint_t[0])

    @property
    def t_end(self) -> float:
        return float(max(self.joint_t[-1], self.ball_t[-1]) if self.ball_t.size
                     else self.joint_t[-1])

    def q_at(self, t: float) -> np.ndarray:
        """Joint positions of the newest sample at or before ``t`` (the first one before it)."""
        k = max(int(np.searchsorted(self.joint_t, t, side='right')) - 1, 0)
        return self.joint_q[k]

    def balls_at(self, t: float) -> np.ndarray:
        """Ball centres (balls, 3) of the newest truth sample at or before ``t`` (NaN: none)."""
        k = int(np.searchsorted(self.ball_t, t, side='right')) - 1
        if k < 0:
            return np.full(self.ball_p.shape[1:], np.nan)
        return self.ball_p[k]

    def counts_at(self, t: float) -> dict[str, int]:
        """Strikes, wall hits and drops (juggler_bringup.scoring) up to and including ``t``,
        summed over the balls."""
        by_ball: dict[int, list[str]] = {}
        for ti, ball_id, body in self.impacts:
            if ti <= t:
                by_ball.setdefault(ball_id, []).append(body)
        counts = [tally(bodies) for bodies in by_ball.values()]
        return {'strikes': sum(c.strikes for c in counts),
                'wall hits': sum(c.wall_hits for c in counts),
                'drops': sum(c.drops for c in counts)}


@dataclass(frozen=True)
class VideoCamera:
    """A MuJoCo free camera (``mjvCamera``) and the pinhole projection it renders with."""

    lookat: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float
    fovy: float = 45.0

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World directions of the image right, image up and the view direction."""
        az, el = math.radians(self.azimuth), math.radians(self.elevation)
        forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az),
                            math.sin(el)])
        up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
        return np.cross(forward, up), up, forward

    def position(self) -> np.ndarray:
        return np.asarray(self.lookat) - self.distance * self.axes()[2]

    def project(self, points: np.ndarray, width: int, height: int) -> np.ndarray:
        """Pixel coordinates (N, 2) (column, row) of world points in a width x height image."""
        right, up, forward = self.axes()
        rel = np.atleast_2d(np.asarray(points, float)) - self.position()
        x, y, z = rel @ right, rel @ up, rel @ forward
        f = 0.5 * height / math.tan(math.radians(self.fovy) / 2)
        return np.column_stack([0.5 * width + f * x / z, 0.5 * height - f * y / z])

    def mjv_camera(self) -> mujoco.MjvCamera:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = self.lookat
        cam.distance, cam.azimuth, cam.elevation = self.distance, self.azimuth, self.elevation
        return cam


@dataclass(frozen=True)
class VideoResult:
    """What :func:`render_bag_video` wrote."""

    path: Path
    frames: int
    width: int
    height: int
    fps: float
    t_start: float
    t_end: float
    wall_seconds: float
    robot: str
    camera: VideoCamera

    @property
    def sim_seconds(self) -> float:
        return self.frames / self.fps


# -- reading ---------------------------------------------------------------------------------
def detect_robot(joint_names: set[str] | None, custom_data: dict[str, str]) -> RobotDescription:
    """The robot of a run: by its joint names, else by the bag's ``custom_data``.

    Raises :class:`VideoError` naming what was found and what is known when neither tells.
    """
    if joint_names:
        for robot in ROBOTS.values():
            if set(robot.joint_names) == joint_names:
                return robot
    name = custom_data.get('robot')
    if not name and custom_data.get('scenario'):
        from . import scenario as scenarios
        try:
            sc = scenarios.load(custom_data['scenario'])
        except scenarios.ScenarioError:
            sc = None
        if sc is not None:
            name = str(sc.parameter('juggler_sim', 'robot', 'buehgler'))
    if name in ROBOTS:
        return ROBOTS[name]
    known = '; '.join(f'{r.name}: {", ".join(r.joint_names)}' for r in ROBOTS.values())
    raise VideoError(
        f'cannot tell which robot ran: /joint_states names {sorted(joint_names or [])} match none '
        f'of the known arms ({known}), and the bag metadata names no known robot or scenario '
        f'(custom_data {custom_data}); pass --robot {"|".join(ROBOTS)}')


def read_run(bag: str | Path, robot: str | None = None) -> RecordedRun:
    """Read joint states, ball truth and impacts of a bag (see the module docstring).

    ``robot`` (a :data:`ROBOTS` name) overrides the detection.
    """
    bag = Path(bag)
    custom = load_metadata(bag).custom_data if (bag / METADATA_FILE).is_file() else {}
    joints: list[tuple[float, dict[str, float]]] = []
    balls: list[tuple[float, dict[int, tuple[float, float, float]]]] = []
    impacts: list[tuple[float, int, str]] = []
    try:
        with AnyReader([bag]) as reader:
            topics = {c.topic for c in reader.connections}
            missing = [t for t in (JOINT_STATES_TOPIC, TRUTH_TOPIC) if t not in topics]
            if missing:
                raise VideoError(
                    f'{bag} has no {" and no ".join(missing)}; the video rebuilds the run from '
                    f'the joint states and the simulator ground truth (topics in the bag: '
                    f'{sorted(topics)})')
            wanted = [c for c in reader.connections
                      if c.topic in (JOINT_STATES_TOPIC, TRUTH_TOPIC, IMPACTS_TOPIC)]
            for conn, _, raw in reader.messages(connections=wanted):
                msg = reader.deserialize(raw, conn.msgtype)
                t = stamp_seconds(msg.header)
                if conn.topic == JOINT_STATES_TOPIC:
                    joints.append((t, dict(zip(msg.name, np.asarray(msg.position).tolist()))))
                elif conn.topic == TRUTH_TOPIC:
                    balls.append((t, {int(b.id): (b.position.x, b.position.y, b.position.z)
                                      for b in msg.balls}))
                else:
                    impacts.append((t, int(msg.ball_id), str(msg.body)))
    except AnyReaderError as exc:
        raise VideoError(f'cannot read bag {bag}: {exc}') from exc
    if not joints:
        raise VideoError(f'{bag}: {JOINT_STATES_TOPIC} holds no messages')
    if robot is not None:
        if robot not in ROBOTS:
            raise VideoError(f'unknown robot {robot!r}; known: {sorted(ROBOTS)}')
        description = ROBOTS[robot]
    else:
        description = detect_robot(set(joints[0][1]), custom)
    names = description.joint_names
    absent = [n for n in names if n not in joints[0][1]]
    if absent:
        raise VideoError(f'{bag}: {JOINT_STATES_TOPIC} has no joints {absent} of the '
                         f'{description.name} arm (it has {sorted(joints[0][1])})')
    joints.sort(key=lambda s: s[0])
    balls.sort(key=lambda s: s[0])
    impacts.sort(key=lambda i: i[0])
    n_balls = 1 + max((i for _, b in balls for i in b), default=0)
    ball_p = np.full((len(balls), n_balls, 3), np.nan)
    for k, (_, b) in enumerate(balls):
        for i, p in b.items():
            ball_p[k, i] = p
    return RecordedRun(
        robot=description,
        joint_t=np.array([t for t, _ in joints]),
        joint_q=np.array([[q.get(n, math.nan) for n in names] for _, q in joints]),
        ball_t=np.array([t for t, _ in balls]),
        ball_p=ball_p, impacts=impacts, custom_data=custom)


# -- scene -----------------------------------------------------------------------------------
def _people_scene(robot: RobotDescription, n_balls: int, width: int, height: int
                  ) -> mujoco.MjModel:
    """The robot's scene, recoloured and lit for people (see the module docstring)."""
    spec = build_spec(SceneOptions(robot=robot, n_balls=max(n_balls, 1), cameras=False))
    vis = spec.visual
    vis.global_.offwidth = max(int(vis.global_.offwidth), width)
    vis.global_.offheight = max(int(vis.global_.offheight), height)
    vis.headlight.active = 1
    vis.headlight.ambient = [0.35, 0.35, 0.35]
    vis.headlight.diffuse = [0.45, 0.45, 0.45]
    vis.headlight.specular = [0.1, 0.1, 0.1]
    spec.add_texture(name='video_sky', type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.55, 0.65, 0.8],
                     rgb2=[0.15, 0.15, 0.2], width=256, height=256)
    spec.add_texture(name='video_grid', type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.32, 0.34, 0.36],
                     rgb2=[0.42, 0.44, 0.46], width=256, height=256)
    floor = spec.add_material(name='video_floor', texrepeat=[16, 16], reflectance=0.0)
    floor.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = 'video_grid'
    spec.add_material(name='video_arm', rgba=[0.62, 0.64, 0.68, 1], specular=0.3, shininess=0.3)
    spec.add_material(name='video_striker', rgba=[0.85, 0.12, 0.1, 1], specular=0.3)
    spec.add_material(name='video_wall', rgba=[0.78, 0.8, 0.74, 1], specular=0.0)
    spec.add_material(name='video_ball', rgba=[1.0, 0.55, 0.05, 1], emission=0.35, specular=0.5)
    balls = {f'ball{i}' for i in range(max(n_balls, 1))}
    for geom in spec.geoms:
        if geom.name in balls:
            geom.material = 'video_ball'
        elif geom.name == robot.floor_geom:
            geom.material = 'video_floor'
        elif robot.wall_geom is not None and geom.name == robot.wall_geom:
            geom.material = 'video_wall'
        elif geom.name == robot.striker_geom:
            geom.material = 'video_striker'
        else:
            geom.material = 'video_arm'
    spec.worldbody.add_light(name='video_sun', pos=[0.0, 0.0, 4.0], dir=[0.0, 0.3, -1.0],
                             diffuse=[0.5, 0.5, 0.5], specular=[0.2, 0.2, 0.2],
                             castshadow=False)
    return spec.compile()


class _Pose:
    """Puts a recorded state into a private ``MjData`` (arm joints, balls; hidden when out)."""

    def __init__(self, model: mujoco.MjModel, robot: RobotDescription, n_balls: int) -> None:
        self.model, self.data = model, mujoco.MjData(model)
        self.arm = np.array([model.jnt_qposadr[model.joint(n).id] for n in robot.joint_names])
        self.ball_qadr = [int(model.jnt_qposadr[model.joint(f'ball{i}').id])
                          for i in range(n_balls)]
        self.ball_geom = np.array([model.geom(f'ball{i}').id for i in range(n_balls)], int)
        # a geom colour other than MuJoCo's default grey wins over the material's: the balls
        # get their material's colour, and alpha 0 while out of play (not drawn at all)
        self.ball_rgba = model.mat_rgba[model.geom_matid[self.ball_geom]].copy()

    def set(self, q: np.ndarray, balls: np.ndarray, kinematics_only: bool = False) -> None:
        m, d = self.model, self.data
        d.qpos[self.arm] = q
        for i, adr in enumerate(self.ball_qadr):
            shown = i < len(balls) and bool(np.all(np.isfinite(balls[i])))
            if shown:
                d.qpos[adr:adr + 3] = balls[i]
                d.qpos[adr + 3:adr + 7] = (1.0, 0.0, 0.0, 0.0)
            m.geom_rgba[self.ball_geom[i]] = self.ball_rgba[i]
            m.geom_rgba[self.ball_geom[i], 3] = 1.0 if shown else 0.0
        if kinematics_only:
            mujoco.mj_kinematics(m, d)
        else:
            mujoco.mj_forward(m, d)


def frame_camera(points: np.ndarray, azimuth: float, elevation: float, aspect: float,
                 fovy: float = 45.0, margin: float = 1.1) -> VideoCamera:
    """A free camera looking along (azimuth, elevation) that sees every point of ``points``.

    The distance is the smallest that keeps each point inside the vertical and horizontal field
    of view, times ``margin``; the look-at point starts at the centre of the points' bounding
    box and is then moved (twice) so that their image is centred too.
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    ty = math.tan(math.radians(fovy) / 2)
    tx = ty * aspect
    camera = VideoCamera(tuple(centre), 1.0, azimuth, elevation, fovy)
    right, up, forward = camera.axes()
    for _ in range(3):
        rel = pts - centre
        need = np.maximum(np.abs(rel @ right) / tx, np.abs(rel @ up) / ty) - rel @ forward
        distance = margin * float(max(need.max(), 0.3))
        camera = VideoCamera(tuple(float(c) for c in centre), distance, azimuth, elevation, fovy)
        # pixel box of the points -> move the look-at point by its offset from the image centre
        # (at the look-at depth, 1 px = 2 ty distance / height; here in units of half heights)
        uv = camera.project(pts, 2, 2)
        du, dv = 0.5 * (uv.min(axis=0) + uv.max(axis=0)) - 1.0
        centre = centre + distance * ty * (du * right - dv * up)
    return camera


def _arm_points(run: RecordedRun, pose: _Pose, times: np.ndarray) -> np.ndarray:
    """Corners of every arm geom's bounding box (not floor, wall, balls) at ``times``."""
    m = pose.model
    skip = {m.geom(n).id for n in _UNFRAMED if mujoco.mj_name2id(
        m, mujoco.mjtObj.mjOBJ_GEOM, n) >= 0} | set(pose.ball_geom.tolist())
    arm_geoms = [g for g in range(m.ngeom) if g not in skip]
    # geom_aabb: centre and half sizes of the geom's box, in the geom's frame
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    local = [m.geom_aabb[g, :3] + signs * m.geom_aabb[g, 3:] for g in arm_geoms]
    pts = []
    for t in times:
        pose.set(run.q_at(t), np.empty((0, 3)), kinematics_only=True)
        for g, corners in zip(arm_geoms, local):
            pts.append(pose.data.geom_xpos[g] + corners @ pose.data.geom_xmat[g].reshape(3, 3).T)
    return np.vstack(pts)


def _framing_points(run: RecordedRun, pose: _Pose, t0: float, t1: float,
                    samples: int = 60) -> np.ndarray:
    """Points the camera must see from ``t0`` to ``t1``: the arm, and the balls near the base."""
    pts = [_arm_points(run, pose, np.linspace(t0, t1, samples))]
    inside = (run.ball_t >= t0) & (run.ball_t <= t1)
    ball = run.ball_p[inside].reshape(-1, 3)
    ball = ball[np.all(np.isfinite(ball), axis=1)]
    ball = ball[np.hypot(ball[:, 0], ball[:, 1]) < FRAME_RADIUS]
    if len(ball):
        pts.append(ball[:: max(1, len(ball) // 2000)])
    return np.vstack(pts)


def _auto_azimuth(run: RecordedRun, pose: _Pose, t0: float, t1: float,
                  samples: int = 60) -> float:
    """Azimuth looking across the striker's mean direction from the base (see VIEWS)."""
    striker = pose.model.geom(run.robot.striker_geom).id
    xy = []
    for t in np.linspace(t0, t1, samples):
        pose.set(run.q_at(t), np.empty((0, 3)), kinematics_only=True)
        xy.append(pose.data.geom_xpos[striker, :2].copy())
    dx, dy = np.mean(xy, axis=0)
    return math.degrees(math.atan2(dy, dx)) + SIDE_VIEW_ANGLE


# -- overlay ---------------------------------------------------------------------------------
def _put_text(img: np.ndarray, text: str, org: tuple[int, int], scale: float) -> None:
    """White text on a darkened box (readable on sky, floor and arm alike)."""
    font, thick = cv2.FONT_HERSHEY_SIMPLEX, max(1, round(2 * scale))
    (w, h), base = cv2.getTextSize(text, font, scale, thick)
    pad = max(2, round(6 * scale))
    x0, y0 = max(org[0] - pad, 0), max(org[1] - h - pad, 0)
    x1, y1 = min(org[0] + w + pad, img.shape[1]), min(org[1] + base + pad, img.shape[0])
    img[y0:y1, x0:x1] = (img[y0:y1, x0:x1] * 0.4).astype(np.uint8)
    cv2.putText(img, text, org, font, scale, (255, 255, 255), thick, cv2.LINE_AA)


def _overlay(img: np.ndarray, run: RecordedRun, t: float) -> None:
    """Sim time and the impact counters at the top left, the scenario at the bottom left."""
    scale = img.shape[0] / 720.0
    margin = round(20 * scale)
    counts = run.counts_at(t)
    shown = [f'{n} {k}' for k, n in counts.items() if k == 'strikes' or n]
    _put_text(img, f'sim t = {t:6.2f} s    ' + '    '.join(shown),
              (margin, margin + round(30 * scale)), 0.9 * scale)
    label = f'{run.custom_data.get("scenario", "run")} ({run.robot.name})'
    _put_text(img, label, (margin, img.shape[0] - margin), 0.7 * scale)


# -- the video -------------------------------------------------------------------------------
def render_bag_video(bag: str | Path, out: str | Path, *, fps: float = 30.0,
                     start: float = 0.0, duration: float | None = None, width: int = 960,
                     height: int = 540, robot: str | None = None,
                     progress: Callable[[str], None] | None = print,
                     progress_period_s: float = 5.0) -> VideoResult:
    """Render the run in ``bag`` to the MP4 ``out``.

    Args:
        bag: rosbag2 folder (or ``.mcap``) with ``/joint_states`` and ``/sim/ball_truth``.
        out: the video file (``.mp4``); its folder is created.
        fps: frames per second of sim time, and the playback rate (real time).
        start: sim seconds after the first stamp at which the video begins.
        duration: sim seconds to render (default: to the end of the bag).
        width, height: frame size (px).
        robot: a :data:`ROBOTS` name, overriding the detection from the bag.
        progress: called with a line of progress every ``progress_period_s`` wall seconds
            (and once at the end); ``None`` for silence.
    """
    if fps <= 0 or width < 16 or height < 16:
        raise VideoError(f'need fps > 0 and a frame of at least 16x16 px, got fps={fps}, '
                         f'{width}x{height}')
    wall0 = time.monotonic()
    run = read_run(bag, robot)
    t0 = run.t_start + max(start, 0.0)
    t1 = run.t_end if duration is None else min(run.t_end, t0 + duration)
    if t1 < t0:
        raise VideoError(f'start {start} s is past the end of the run '
                         f'({run.t_end - run.t_start:.2f} s of sim time)')
    n_frames = int(math.floor((t1 - t0) * fps + 1e-9)) + 1
    n_balls = run.ball_p.shape[1]
    model = _people_scene(run.robot, n_balls, width, height)
    pose = _Pose(model, run.robot, n_balls)
    azimuth, elevation = VIEWS.get(run.robot.name, (None, -18.0))
    if azimuth is None:
        azimuth = _auto_azimuth(run, pose, t0, t1)
    camera = frame_camera(_framing_points(run, pose, t0, t1), azimuth, elevation, width / height,
                          fovy=float(model.vis.global_.fovy))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*'mp4v'), float(fps),
                             (width, height))
    if not writer.isOpened():
        raise VideoError(f'OpenCV cannot write an mp4v video to {out} (is the suffix .mp4?)')
    renderer = mujoco.Renderer(model, height, width)
    try:
        mjcam = camera.mjv_camera()
        rgb = np.empty((height, width, 3), np.uint8)
        render0 = last = time.monotonic()
        for k in range(n_frames):
            t = t0 + k / fps
            pose.set(run.q_at(t), run.balls_at(t))
            renderer.update_scene(pose.data, camera=mjcam)
            renderer.render(out=rgb)
            frame = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
            _overlay(frame, run, t)
            writer.write(frame)
            now = time.monotonic()
            if progress is not None and now - last >= progress_period_s:
                progress(f'video: frame {k + 1}/{n_frames} (sim {t - run.t_start:.1f} s), '
                         f'{(k + 1) / (now - render0):.1f} frames/s')
                last = now
    finally:
        renderer.close()
        writer.release()
    wall = time.monotonic() - wall0
    result = VideoResult(out, n_frames, width, height, float(fps), t0, t0 + (n_frames - 1) / fps,
                         wall, run.robot.name, camera)
    if progress is not None:
        progress(f'video: wrote {out}: {n_frames} frames {width}x{height} at {fps:g} fps '
                 f'({result.sim_seconds:.1f} s) in {wall:.1f} s wall')
    return result
