"""Simulated stereo camera pair: MJCF cameras, rendering, noise (no ROS).

The pair's geometry (intrinsics, poses, projection, CameraInfo) is
:mod:`juggler_sim.stereo_geometry` (re-exported here); the headless GL set-up is
:mod:`juggler_sim.gl_backend`.

Rendering
---------
White, self-luminous balls on black (everything else has zero colour and emission, no lights, no
headlight); shadows, reflections, skybox and MSAA off. ``mujoco.Renderer`` on EGL (OSMesa
fallback, chosen by :mod:`juggler_sim.gl_backend` before ``import mujoco``); a renderer must
be created and used in the same thread. :class:`StereoRenderer` owns a private model and
``MjData``, so a separate process that only knows the joint positions and the ball positions can
render (:meth:`StereoRenderer.render_pair`).

Noise (:class:`CameraNoise`)
----------------------------
* ``pixel_sigma``: per frame and per camera the rendered image is displaced by a random sub-pixel
  shift ``(du, dv) ~ N(0, sigma^2)`` per axis (camera vibration / read-out jitter), realised by
  moving the principal point the renderer uses, while the published CameraInfo keeps the nominal
  one. Every blob centroid in that image then scatters by ``sigma`` px per axis.
* ``intensity_sigma``: additive Gaussian grey-level noise (0 = off).
* ``drop_probability``: a frame (both images) is lost with this probability; a dropped frame is
  not rendered.
All random draws come from one ``numpy.random.Generator`` seeded at construction.
"""

from __future__ import annotations

from dataclasses import dataclass

# the GL backend (MUJOCO_GL) must be chosen before anything imports mujoco
from juggler_sim.gl_backend import select_gl_backend  # noqa: F401  # isort: skip

import numpy as np  # noqa: E402

from juggler_sim.stereo_geometry import (  # noqa: E402, F401  (re-exported)
    NO_NOISE,
    CameraModel,
    CameraNoise,
    StereoConfig,
    StereoGeometry,
    cylinder_points,
    fits_in_view,
    look_at_rotation,
)


def _mat_to_quat_wxyz(R: np.ndarray) -> np.ndarray:
    import mujoco
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, float).reshape(-1))
    return q


# ------------------------------------------------------------------------------------------------
# MJCF side (called by juggler_sim.scene)

#: sensor pixel pitch used to express the intrinsics in MuJoCo's length units (any value works)
_PIXEL_PITCH = 1e-5


def add_stereo_cameras(spec, config: StereoConfig) -> None:
    """Add the two cameras of ``config`` to an ``MjSpec`` (world-fixed, intrinsics-based)."""
    geom = StereoGeometry(config)
    gl = spec.visual.global_
    gl.offwidth = max(int(gl.offwidth), config.width)
    gl.offheight = max(int(gl.offheight), config.height)
    for cam in geom.cameras:
        # MuJoCo camera frame: looks along -z, y up = optical (x, -y, -z)
        R_mj = cam.R_world_optical @ np.diag([1.0, -1.0, -1.0])
        c = spec.worldbody.add_camera(name=cam.name, pos=cam.position.tolist(),
                                      quat=_mat_to_quat_wxyz(R_mj).tolist())
        c.resolution = [config.width, config.height]
        c.sensor_size = [config.width * _PIXEL_PITCH, config.height * _PIXEL_PITCH]
        c.focal_pixel = [config.fx, config.fx]
        c.principal_pixel = [0.0, 0.0]


def configure_black_visuals(spec) -> None:
    """Visual settings for white-on-black rendering: no headlight, no shadows, no MSAA."""
    hl = spec.visual.headlight
    hl.active = 0
    hl.ambient = [0, 0, 0]
    hl.diffuse = [0, 0, 0]
    hl.specular = [0, 0, 0]
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.rgba.haze = [0, 0, 0, 1]
    spec.visual.rgba.fog = [0, 0, 0, 1]


# ------------------------------------------------------------------------------------------------
# rendering


@dataclass
class StereoFrame:
    """One exposure of the pair.

    Attributes:
        left, right: mono8 images (height, width), or ``None`` if the frame was dropped.
        dropped: the frame was lost (no images; the CameraInfo still applies).
        jitter: applied image shift (du, dv) in px, rows left/right (zeros with noise off).
    """

    left: np.ndarray | None
    right: np.ndarray | None
    dropped: bool
    jitter: np.ndarray


#: geom group the renderer does not draw
_HIDDEN_GROUP = 5
#: site group of the camera-calibration marker (juggler_description.calibration_marker)
_MARKER_SITE_GROUP = 3


class StereoRenderer:
    """Renders the stereo pair from joint positions and ball positions, with its own model copy.

    Create and use it in one thread (an OpenGL context is bound to its thread).

    Args:
        options: a :class:`juggler_sim.scene.SceneOptions` (the model is built from it); must
            have ``cameras=True``. Its stereo config (and its noise) is used unless ``noise``
            overrides the noise.
        seed: seed of the noise RNG.
        noise: overrides the config's noise model (``NO_NOISE`` for exact geometry).
        marker: also draw the camera-calibration marker on the striker (the robot files' site
            ``calibration_marker``, site group 3; a real rig's LED switched on).
    """

    def __init__(self, options=None, seed: int = 0, noise: CameraNoise | None = None,
                 marker: bool = False):
        import mujoco

        from .scene import SceneOptions, build_model  # (import cycle: scene imports this module)
        self._mujoco = mujoco
        self.options = options if options is not None else SceneOptions()
        self.config = self.options.stereo_config
        self.noise = noise if noise is not None else self.config.noise
        self.geometry = StereoGeometry(self.config)
        self.model = build_model(self.options)
        self.data = mujoco.MjData(self.model)
        self.rng = np.random.default_rng(seed)
        robot = self.options.robot_description
        m = self.model
        self._arm_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in robot.joint_names])
        self._ball_qadr = np.array([m.jnt_qposadr[m.joint(f'ball{i}').id]
                                    for i in range(self.options.n_balls)], dtype=int)
        self._ball_geom = np.array([m.geom(f'ball{i}').id for i in range(self.options.n_balls)],
                                   dtype=int)
        self._ball_alpha = m.geom_rgba[self._ball_geom, 3].copy()
        self._cam_ids = [m.camera(c.name).id for c in self.geometry.cameras]
        self._intrinsic0 = m.cam_intrinsic[self._cam_ids].copy()
        # MuJoCo's principal point (pixel units, offset from the image centre) that makes the
        # rendered image match CameraInfo's cx = (W - 1) / 2; jitter is added to it
        self._principal0 = self._intrinsic0[:, 2:4].copy()
        self._renderer = mujoco.Renderer(m, self.config.height, self.config.width)
        # The floor is black and lies below every ball the cameras must see, so it is left out
        # of the render: MuJoCo draws a plane as a grid, most of an image's rendering cost
        # (docs/results.md). The wall plane likewise: black, and behind every ball (the optical
        # centres and the balls are on the same side of it).
        self._vopt = mujoco.MjvOption()
        for name in (robot.floor_geom, robot.wall_geom):
            if name is not None:
                m.geom_group[m.geom(name).id] = _HIDDEN_GROUP
        self._vopt.geomgroup[_HIDDEN_GROUP] = 0
        # sites stay hidden (the robot files' frames are group 4) but for the marker's group
        self._vopt.sitegroup[:] = 0
        self.show_marker(marker)
        scn = self._renderer.scene
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                     mujoco.mjtRndFlag.mjRND_SKYBOX, mujoco.mjtRndFlag.mjRND_FOG,
                     mujoco.mjtRndFlag.mjRND_HAZE):
            scn.flags[flag] = 0
        self._rgb = np.empty((self.config.height, self.config.width, 3), np.uint8)

    def show_marker(self, visible: bool) -> None:
        """Draw the camera-calibration marker from the next render on (or stop drawing it)."""
        self._vopt.sitegroup[_MARKER_SITE_GROUP] = int(visible)

    def close(self) -> None:
        """Release the OpenGL context."""
        if getattr(self, '_renderer', None) is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> 'StereoRenderer':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def set_state(self, q: np.ndarray, ball_positions: np.ndarray | None) -> None:
        """Set the private MjData: arm joints ``q``, ball ``i`` at ``ball_positions[i]``.

        Rows of ``ball_positions`` that are NaN, and balls beyond its length, are not rendered.
        """
        m, d = self.model, self.data
        d.qpos[self._arm_qadr] = np.asarray(q, float)
        alpha = np.zeros(len(self._ball_geom))
        if ball_positions is not None:
            bp = np.atleast_2d(np.asarray(ball_positions, float))
            if bp.size == 0:
                bp = bp.reshape(0, 3)
            n = min(len(bp), len(self._ball_qadr))
            for i in range(n):
                if np.all(np.isfinite(bp[i])):
                    a = self._ball_qadr[i]
                    d.qpos[a:a + 3] = bp[i]
                    d.qpos[a + 3:a + 7] = (1.0, 0.0, 0.0, 0.0)
                    alpha[i] = self._ball_alpha[i]
        m.geom_rgba[self._ball_geom, 3] = alpha
        self._mujoco.mj_forward(m, d)

    def render_camera(self, index: int, shift: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """Render camera ``index`` (0 left, 1 right) of the current state as mono8 (H, W).

        ``shift`` moves the image content by (du, dv) px (used for the jitter noise).
        """
        m = self.model
        cid = self._cam_ids[index]
        cam = self.geometry.cameras[index]
        off_axis = (cam.K[0, 2] - (cam.width - 1) / 2.0, cam.K[1, 2] - (cam.height - 1) / 2.0)
        m.cam_intrinsic[cid, 2:4] = self._principal0[index] + _shift_to_principal(
            (shift[0] + off_axis[0], shift[1] + off_axis[1]))
        self._renderer.update_scene(self.data, camera=cid, scene_option=self._vopt)
        self._renderer.render(out=self._rgb)
        return np.ascontiguousarray(self._rgb[:, :, 0])

    def render_pair(self, q: np.ndarray, ball_positions: np.ndarray | None,
                    noise: bool = True) -> StereoFrame:
        """Render both cameras for arm joints ``q`` and balls at ``ball_positions`` (N, 3).

        Args:
            q: arm joint positions (rad), in the robot's joint order.
            ball_positions: ball centres (m, world); NaN rows are not rendered.
            noise: apply the noise model (jitter, intensity noise, drops).
        """
        nz = self.noise if noise else NO_NOISE
        if nz.drop_probability > 0 and self.rng.random() < nz.drop_probability:
            return StereoFrame(None, None, True, np.zeros((2, 2)))
        jitter = (self.rng.normal(0.0, nz.pixel_sigma, size=(2, 2)) if nz.pixel_sigma > 0
                  else np.zeros((2, 2)))
        self.set_state(q, ball_positions)
        images = []
        for k in range(2):
            img = self.render_camera(k, tuple(jitter[k]))
            if nz.intensity_sigma > 0:
                noisy = img.astype(np.float32)
                noisy += self.rng.normal(0.0, nz.intensity_sigma, img.shape).astype(np.float32)
                img = np.clip(noisy, 0, 255).astype(np.uint8)
            images.append(img)
        return StereoFrame(images[0], images[1], False, jitter)


def _shift_to_principal(shift: tuple[float, float]) -> np.ndarray:
    """MuJoCo principal-point change (length units) that shifts the image by (du, dv) px."""
    du, dv = shift
    # measured: MuJoCo's principal offset moves the image content against both pixel axes
    return -np.array([du, dv]) * _PIXEL_PITCH


__all__ = [
    'CameraModel', 'CameraNoise', 'NO_NOISE', 'StereoConfig', 'StereoFrame', 'StereoGeometry',
    'StereoRenderer', 'add_stereo_cameras', 'configure_black_visuals', 'cylinder_points',
    'fits_in_view', 'look_at_rotation', 'select_gl_backend',
]
