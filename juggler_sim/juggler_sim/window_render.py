"""Render only windows around the balls: the same images as a full render, at a fraction of the
cost.

The simulated cameras see white balls on black (juggler_sim.stereo_rig): every other pixel of a
frame is 0 whatever the arm does, and the arm matters only where it hides a ball. So each camera
renders a small square window around each ball's projection (with the arm, which occludes it
there exactly as in the full frame) into a black image. The window is the full camera's frustum
cut down to those pixels: the sensor size shrinks to the window's and the principal point moves
by the window's offset, at whole-pixel offsets, so every pixel is rasterised at the same ray as
in the full frame (the test compares the two).

Cost on this machine: a 640 x 480 render with llvmpipe is dominated by its pixels; a 64 x 64
window costs a small part of it (``juggler bench`` measures both). A ball too near the cameras
for its disc to fit a window, and a ball outside the image, fall back to the full frame.

A window's render still hands llvmpipe every geom the cameras draw, and each costs its vertex
work and draw call whether or not any of it lands in the 64 x 64 pixels. So each window is drawn
with only the geoms whose bounding sphere (``geom_rbound`` about ``geom_xpos``) reaches into the
window's own frustum, the pyramid through its four edges (widened by a margin); a geom wholly
outside one of those planes has no pixel in the window, so the image is the same (the test
compares with the full render, the striker hiding part of a ball included). Measured
(``render_pair``, 50 random states near the start pose, same process, process_time, load ~20):
1.93 -> 1.77 ms per pair for the Buehgler arm (7 of its 8 geoms culled per window), 2.26 ->
1.77 ms for the wall arm (~10 of 11).
"""

from __future__ import annotations

import numpy as np

from juggler_sim.stereo_rig import (
    _HIDDEN_GROUP,
    _PIXEL_PITCH,
    StereoRenderer,
    _shift_to_principal,
)

#: default window side, px: a ball of radius 0.02 m at fx 700 px fits it beyond ~0.5 m
DEFAULT_WINDOW = 64
#: pixels kept between a ball's disc and the window's border
_MARGIN_PX = 4
#: pixels the frustum a geom is culled against is widened by on every side (beyond the image
#: shift of the jitter noise): rasterisation rules and rounding never reach that far
_CULL_MARGIN_PX = 2.0


class WindowedStereoRenderer(StereoRenderer):
    """:class:`StereoRenderer` that renders a ``window`` x ``window`` square around each ball."""

    def __init__(self, options=None, seed: int = 0, noise=None, window: int = DEFAULT_WINDOW):
        super().__init__(options, seed, noise)
        import mujoco
        cfg = self.config
        if not 8 <= window <= min(cfg.width, cfg.height):
            raise ValueError(f'window must be 8..{min(cfg.width, cfg.height)} px, got {window}')
        self.window = int(window)
        self._small = mujoco.Renderer(self.model, self.window, self.window)
        for flag, value in enumerate(self._renderer.scene.flags):
            self._small.scene.flags[flag] = value
        self._small_rgb = np.empty((self.window, self.window, 3), np.uint8)
        self._sensor0 = self.model.cam_sensorsize[self._cam_ids].copy()
        self._balls = np.zeros((0, 3))
        # the geoms a window may be drawn with: those the cameras draw at all (the floor and the
        # wall are hidden), with their bounding spheres; the groups, to restore after culling
        m = self.model
        self._drawn = np.flatnonzero(m.geom_group != _HIDDEN_GROUP)
        self._rbound = m.geom_rbound[self._drawn].copy()
        self._group0 = m.geom_group.copy()
        self.windows_rendered = 0
        self.full_renders = 0
        self.geoms_culled = 0

    def close(self) -> None:
        if getattr(self, '_small', None) is not None:
            self._small.close()
            self._small = None
        super().close()

    def set_state(self, q: np.ndarray, ball_positions: np.ndarray | None) -> None:
        super().set_state(q, ball_positions)
        if ball_positions is None:
            self._balls = np.zeros((0, 3))
            return
        bp = np.atleast_2d(np.asarray(ball_positions, float)).reshape(-1, 3)
        bp = bp[:len(self._ball_qadr)]
        self._balls = bp[np.all(np.isfinite(bp), axis=1)]

    def _window_origins(
        self, index: int, shift: tuple[float, float]
    ) -> list[tuple[int, int]] | None:
        """Top-left pixels of the windows of camera ``index``; None: render the full frame."""
        cam = self.geometry.cameras[index]
        if len(self._balls) == 0:
            return []
        side = ('left', 'right')[index]
        depth = self.geometry.to_left_optical(self._balls)[:, 2]
        if np.any(depth <= 0.05):
            return None
        uv = self.geometry.project(self._balls, side) + np.asarray(shift)
        radius_px = cam.K[0, 0] * 0.02 / depth
        w, W, H = self.window, cam.width, cam.height
        origins = []
        for (u, v), r in zip(uv, radius_px):
            if 2 * (r + _MARGIN_PX) > w:
                return None
            if u < -r or v < -r or u > W - 1 + r or v > H - 1 + r:
                continue                      # not in this image
            u0 = int(np.clip(round(u - w / 2), 0, W - w))
            v0 = int(np.clip(round(v - w / 2), 0, H - w))
            if (u0, v0) not in origins:
                origins.append((u0, v0))
        return origins

    def _outside_window(self, index: int, u0: int, v0: int,
                        shift: tuple[float, float]) -> np.ndarray:
        """Of ``self._drawn``, the geoms whose bounding sphere lies wholly outside one of the
        four planes through camera ``index``'s centre and the window's edges.

        A point X (optical frame, z forward) shows at u = fx X_x / X_z + cx + du: it is right of
        the edge u = a where fx X_x + (cx + du - a) X_z >= 0, a plane through the centre with
        normal (fx, 0, cx + du - a); likewise the other three edges.
        """
        cam = self.geometry.cameras[index]
        fx, cx, cy = cam.K[0, 0], cam.K[0, 2], cam.K[1, 2]
        w, du, dv = self.window, shift[0], shift[1]
        margin = _CULL_MARGIN_PX + abs(du) + abs(dv)   # whatever the jitter's sign convention
        u_lo, u_hi = u0 - 0.5 - margin, u0 + w - 0.5 + margin
        v_lo, v_hi = v0 - 0.5 - margin, v0 + w - 0.5 + margin
        x = (self.data.geom_xpos[self._drawn] - cam.position) @ cam.R_world_optical
        normals = np.array([[fx, 0.0, cx - u_lo], [-fx, 0.0, u_hi - cx],
                            [0.0, fx, cy - v_lo], [0.0, -fx, v_hi - cy]])
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        return np.any(x @ normals.T < -self._rbound[:, None], axis=1) & (self._rbound > 0)

    def render_camera(self, index: int, shift: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        origins = self._window_origins(index, shift)
        if origins is None:
            self.full_renders += 1
            return super().render_camera(index, shift)
        m, cid = self.model, self._cam_ids[index]
        cam = self.geometry.cameras[index]
        W, H, w = cam.width, cam.height, self.window
        image = np.zeros((H, W), np.uint8)
        off_axis = (cam.K[0, 2] - (W - 1) / 2.0, cam.K[1, 2] - (H - 1) / 2.0)
        principal = self._principal0[index] + _shift_to_principal(
            (shift[0] + off_axis[0], shift[1] + off_axis[1]))
        m.cam_sensorsize[cid] = (w * _PIXEL_PITCH, w * _PIXEL_PITCH)
        try:
            for u0, v0 in origins:
                # the window's centre relative to the image's, px; moving the sensor's centre
                # there is the principal point moving the other way (_shift_to_principal)
                du, dv = u0 + w / 2.0 - W / 2.0, v0 + w / 2.0 - H / 2.0
                m.cam_intrinsic[cid, 2:4] = principal - _shift_to_principal((du, dv))
                culled = self._drawn[self._outside_window(index, u0, v0, shift)]
                m.geom_group[culled] = _HIDDEN_GROUP
                try:
                    self._small.update_scene(self.data, camera=cid, scene_option=self._vopt)
                finally:
                    m.geom_group[culled] = self._group0[culled]
                self.geoms_culled += len(culled)
                self._small.render(out=self._small_rgb)
                patch = image[v0:v0 + w, u0:u0 + w]
                np.maximum(patch, self._small_rgb[:, :, 0], out=patch)
                self.windows_rendered += 1
        finally:
            m.cam_sensorsize[cid] = self._sensor0[index]
        return image
