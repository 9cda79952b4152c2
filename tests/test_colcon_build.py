"""Every package is a valid colcon package: build the workspace as a full ROS 2 install would.

colcon (from PyPI) builds juggler_msgs with CMake and the five ament_python packages with
setuptools into a temporary install space; the result is then imported from that install space
alone (not the development venv's editable packages) and its executables sit in
lib/PACKAGE/EXECUTABLE where `ros2 run` looks.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = [
    "juggler_msgs",
    "juggler_description",
    "juggler_sim",
    "juggler_vision",
    "juggler_control",
    "juggler_bringup",
]

pytestmark = pytest.mark.integration


def test_colcon_build_and_import(tmp_path: Path) -> None:
    colcon = Path(sys.prefix) / 'bin' / 'colcon'
    if not colcon.exists():
        pytest.fail('colcon is not installed in the venv (requirements.txt lists it)')
    env = dict(os.environ, PATH=f'{sys.prefix}/bin:{os.environ["PATH"]}',
               AMENT_PREFIX_PATH=sys.prefix, CMAKE_PREFIX_PATH=sys.prefix)
    # Build from a copy of the sources: colcon must not need anything the venv set-up made.
    src = tmp_path / 'src'
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, src / pkg, ignore=shutil.ignore_patterns('__pycache__',
                                                                              '*.egg-info'))
    result = subprocess.run(
        [str(colcon), '--log-base', str(tmp_path / 'log'), 'build', '--base-paths', str(src),
         '--build-base', str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install'),
         '--cmake-args', '-DBUILD_TESTING=OFF', f'-DPython3_EXECUTABLE={sys.executable}'],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert 'Summary: 6 packages finished' in result.stdout

    install = tmp_path / 'install'
    site = [str(p) for p in sorted(install.glob('*/lib/python3.12/site-packages'))]
    run_env = dict(os.environ, PYTHONPATH=os.pathsep.join(site),
                   AMENT_PREFIX_PATH=os.pathsep.join(str(install / p) for p in PACKAGES)
                   + os.pathsep + sys.prefix)
    probe = '''
import juggler_msgs.msg, juggler_sim.scene, juggler_control.mirror_law, juggler_interfaces.topics
import juggler_description.robot_models
from ament_index_python.packages import get_package_prefix
from juggler_description.buehgler_kinematics import load_arm_datasheet
juggler_msgs.msg.BallStateArray(); juggler_sim.scene.build_model()
load_arm_datasheet(); juggler_description.robot_models.home_pose('wall_arm')
for m in (juggler_msgs, juggler_description, juggler_sim, juggler_control, juggler_interfaces):
    print(m.__file__)
for p in ('juggler_description', 'juggler_sim', 'juggler_vision', 'juggler_control',
          'juggler_bringup'):
    print(get_package_prefix(p))
'''
    out = subprocess.run([sys.executable, '-c', probe], env=run_env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for line in out.stdout.split():
        assert line.startswith(str(install)), f'{line} is not from the colcon install space'
    for pkg, exe in [('juggler_sim', 'sim'), ('juggler_sim', 'stereo_camera'),
                     ('juggler_control', 'mirror_law'), ('juggler_control', 'torque_controller'),
                     ('juggler_bringup', 'recorder')]:
        assert os.access(install / pkg / 'lib' / pkg / exe, os.X_OK), f'{pkg}/{exe}'
