"""Headless OpenGL for MuJoCo's renderer: EGL, else OSMesa (no ROS).

Importing this module selects the backend; it must happen before the first ``import mujoco``
(:mod:`juggler_sim.stereo_rig`, and through it :mod:`juggler_sim.scene`, import it first).
"""

from __future__ import annotations

import ctypes.util
import os


def select_gl_backend() -> str:
    """Pick MuJoCo's headless GL backend: EGL, else OSMesa; a ``MUJOCO_GL`` already set wins.

    Must run before the first ``import mujoco`` (it runs when this module is imported).
    """
    # Mesa's software rasteriser (llvmpipe, what EGL is without a GPU) splits each frame over
    # worker threads; for two 640x480 images that costs more CPU than it saves (the CPU per
    # stereo pair either way is in docs/results.md). A GPU ignores it.
    os.environ.setdefault('LP_NUM_THREADS', '0')
    if 'MUJOCO_GL' not in os.environ:
        if ctypes.util.find_library('EGL') is None and ctypes.util.find_library('OSMesa'):
            os.environ['MUJOCO_GL'] = 'osmesa'
        else:
            os.environ['MUJOCO_GL'] = 'egl'
    return os.environ['MUJOCO_GL']


select_gl_backend()

__all__ = ['select_gl_backend']
