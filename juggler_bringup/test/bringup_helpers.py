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
