"""A recorded lockstep run is the test bench of every stage: `juggler rerun` of unchanged nodes on
the bag's inputs publishes exactly what the bag recorded.

The inputs are found from the nodes' own subscriptions. The old replay_check fed the observer
only the camera topics and /clock; since the observer also reads /joint_states (the striker's
contact) that gave ball states metres off, and no test noticed. The negative control below is
that behaviour (/joint_states withheld): the same comparison must then fail.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

SIM_SECONDS = 2.0   # the first paddle impact is at ~0.34 s, the second at ~1.1 s
STAGES = {
    'vision': ('stereo_processor,ball_observer', ['/joint_states', '/stereo/left/image_raw'],
               ['/ball/measurements', '/ball/states']),
    'law': ('mirror_law', ['/ball/states'], ['/joint_reference']),
    'controller': ('torque_controller', ['/joint_reference', '/joint_states'],
                   ['/joint_torque_cmd']),
    'upstream': ('stereo_processor,ball_observer,mirror_law,torque_controller',
                 ['/joint_states', '/stereo/right/camera_info'],
                 ['/ball/measurements', '/ball/states', '/joint_reference', '/joint_torque_cmd']),
}


def juggler(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'juggler_bringup.cli', *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope='module')
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp('rerun')
    result = juggler('run', 'one_ball', '--duration', str(SIM_SECONDS), '--record',
                     str(tmp / 'bag'), '--log-dir', str(tmp / 'logs'))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    return tmp / 'bag'


def table_row(output: str, topic: str) -> list[str]:
    """The comparison table's row of ``topic``: topic common differ max-diff ..."""
    return next(line.split() for line in output.splitlines() if line.startswith(topic + ' '))


@pytest.mark.parametrize('stage', list(STAGES))
def test_rerun_of_an_unchanged_stage_is_identical(bag: Path, stage: str):
    nodes, some_inputs, outputs = STAGES[stage]
    result = juggler('rerun', str(bag), '--nodes', nodes)
    text = result.stdout + result.stderr
    assert result.returncode == 0, text[-4000:]
    assert 'identical to the bag' in result.stdout
    replaying = next(line for line in result.stdout.splitlines() if line.startswith('replaying'))
    for topic in some_inputs:
        assert f"'{topic}'" in replaying.split(';')[0], replaying
    for topic in outputs:
        row = table_row(result.stdout, topic)
        common, differ = int(row[1]), int(row[2])
        # one message a camera frame (60 Hz) on the frame topics, else one a control tick
        per_frame = topic in ('/ball/measurements', '/ball/states', '/joint_reference')
        assert common > 0.9 * SIM_SECONDS * (60 if per_frame else 500), row
        assert differ == 0, row


def test_vision_without_joint_states_differs(bag: Path):
    """Today's replay_check behaviour (camera topics only) must fail the same comparison."""
    result = juggler('rerun', str(bag), '--nodes', 'stereo_processor,ball_observer',
                     '--withhold', '/joint_states')
    assert result.returncode == 1, result.stdout[-3000:] + result.stderr[-3000:]
    assert 'DIFFERENT from the bag' in result.stdout
    row = table_row(result.stdout, '/ball/states')
    assert int(row[2]) > 0.5 * SIM_SECONDS * 60, row   # trajectories (one a frame) that differ


def test_what_if_reports_the_moved_outputs_and_the_observer_error(bag: Path, tmp_path: Path):
    result = juggler('rerun', str(bag), '--nodes', 'ball_observer',
                     '--param', 'ball_observer.process_noise=5.0', '--out', str(tmp_path / 'r'))
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "outputs that moved: ['/ball/states']" in result.stdout
    assert int(table_row(result.stdout, '/ball/states')[2]) > 0.5 * SIM_SECONDS * 60
    error = next(line for line in result.stdout.splitlines() if 'position RMS' in line)
    before, after = (float(x) for x in error.split('position RMS')[1].split('mm')[0].split('->'))
    assert before != after and 0 < before < 20, error
    # the rerun bag is a bag like any other, with the changed parameter recorded in it
    again = juggler('rerun', str(tmp_path / 'r'), '--nodes', 'ball_observer')
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
