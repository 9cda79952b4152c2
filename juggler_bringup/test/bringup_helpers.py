"""Helpers of the juggler_bringup tests (not in conftest: tests/ has a conftest of its own,
and `from conftest import` would pick whichever was imported first)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGE_ROOT = HERE.parent


def make_ros_env(tmp_path: Path) -> dict[str, str]:
    """Environment for node subprocesses: own domain id, localhost discovery, our modules."""
    env = dict(os.environ)
    from juggler_bringup.launcher import free_domain_id
    env['ROS_DOMAIN_ID'] = str(free_domain_id())   # no other run on this host uses it
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONPATH'] = os.pathsep.join(
        [str(PACKAGE_ROOT)] + ([env['PYTHONPATH']] if env.get('PYTHONPATH') else []))
    env['PYTHONUNBUFFERED'] = '1'
    from juggler_interfaces.dds_profile import ensure_fastdds_profile
    env.pop('FASTRTPS_DEFAULT_PROFILES_FILE', None)
    ensure_fastdds_profile(env)
    return env


def start(env: dict[str, str], *args: str, log: Path) -> subprocess.Popen:
    """Start ``python args...`` with ``env``, stdout+stderr to ``log``."""
    handle = open(log, 'w')  # noqa: SIM115 - owned by the process
    return subprocess.Popen([sys.executable, *args], env=env, stdout=handle,
                            stderr=subprocess.STDOUT)


def colour_pixels(png: Path, colour: str, tolerance: float = 0.06) -> int:
    """Pixels of ``png`` within ``tolerance`` (per channel, 0..1) of ``colour`` ('#rrggbb'):
    how much of a plotted series made it into the image."""
    import matplotlib.image
    import numpy as np
    rgb = np.array([int(colour[i:i + 2], 16) / 255.0 for i in (1, 3, 5)])
    image = matplotlib.image.imread(png)[..., :3]
    return int((np.abs(image - rgb).max(axis=-1) < tolerance).sum())
