"""``juggler check-driver`` against juggler_sim and the rigid-body driver (real time), as real
processes."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.integration

# Real time on a shared 2-core machine (load averages of 20-40 seen): the test checks that each
# contract check runs and passes for a driver that meets it, with limits wide enough for the
# load (a 0.2 s command timeout, frames rendered however late); the figures at the default
# limits are an experiment (README, "Bring your own robot": 26 of 26 at load ~14).
SIM = {'lockstep': False, 'use_sim_time': False, 'command_timeout': 0.2,
       'control_rate': 500.0, 'camera_rate': 60.0,
       'initial_joint_positions': [-1.3009, -1.5708, 0.0], 'ball_count': 1,
       'initial_balls': [0.0, 0.45, 0.62, 0.0, 0.0, 0.0]}
CAMERA = {'lockstep': False, 'use_sim_time': False, 'max_trigger_age': 10.0}


def _check(ros_domain, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'juggler_bringup.cli', 'check-driver', *args],
                          env=ros_domain, capture_output=True, text=True, timeout=120)


def _passes(ros_domain, *extra: str) -> list[str]:
    res = _check(ros_domain, '--robot', 'buehgler', '--listen', '3', '--min-joint-rate', '50',
                 '--max-jitter', '1000', '--min-camera-rate', '1', '--command-timeout', '0.2',
                 *extra)
    print(res.stdout, res.stderr)
    lines = res.stdout.splitlines()
    for name in ('joint names', 'joint_states stamps increase', 'efforts present', 'left encoding',
                 'right camera_info K D R P', 'stereo pair stamps', 'hold tracked',
                 'refuses NaN', 'refuses wrong names', 'refuses wrong length',
                 'stale command -> zero effort'):
        assert any(line.startswith('PASS') and name in line for line in lines), (name, res.stdout)
    assert res.returncode == 0, res.stdout
    return lines


def test_juggler_sim_passes_check_driver(start_node, ros_domain):
    start_node('juggler_sim', 'sim', 'juggler_sim', SIM)
    start_node('juggler_sim', 'stereo_camera', 'stereo_camera', CAMERA)
    _passes(ros_domain)


def test_rigid_body_driver_passes_check_driver(start_node, ros_domain):
    """The second driver (no MuJoCo, its own free-running Bayer cameras 3 ms apart). Its numpy
    physics costs ~0.6 ms of CPU per control period; at 500 Hz on this loaded machine it did not
    keep up (6-12 Hz of joint states, the hold lost: 22 of 26), so here it runs a 250 Hz
    control period (the contract's checks do not depend on the rate; min-joint-rate is 50)."""
    start_node('juggler_sim', 'rigid_body_driver', 'rigid_body_driver',
               SIM | {'control_rate': 250.0})
    lines = _passes(ros_domain, '--pair-tolerance', '0.005')
    assert any('bayer_rggb8' in line for line in lines if 'left encoding' in line), lines
    pair = next(line for line in lines if 'stereo pair stamps' in line)
    assert 'median 3.00 ms' in pair, pair


def test_check_driver_fails_without_a_driver(ros_domain):
    res = _check(ros_domain, '--listen', '0.5')
    assert res.returncode == 1
    assert 'FAIL  joint_states' in res.stdout and 'nothing received' in res.stdout
