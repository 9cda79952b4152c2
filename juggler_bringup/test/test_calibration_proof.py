"""The proof's wiring: the calibrated files become the nodes' parameters (arm file to the controller
and the law, camera_pose to the processor, restitution to the observer and the law, kappa0 from
it), and the table prints every figure."""

from __future__ import annotations

import pytest
import yaml

from juggler_bringup.calibration_proof import RowScores, _calibrated_overrides, table
from juggler_control.mirror_law import kappa0_for_restitution


def _rig(tmp_path, restitution: dict | None):
    (tmp_path / 'arm_calibrated.yaml').write_text('links: {}\n', encoding='utf-8')
    pose = [0.1, -2.2, 0.9, -0.7, 0.03, -0.03, 0.67]
    (tmp_path / 'cameras.yaml').write_text(yaml.safe_dump(
        {'stereo_processor': {'ros__parameters': {'camera_pose': pose}}}), encoding='utf-8')
    path = None
    if restitution is not None:
        path = tmp_path / 'restitution.yaml'
        path.write_text(yaml.safe_dump({'ball_observer': {'ros__parameters': restitution}}),
                        encoding='utf-8')
    return path


def test_buehgler_files_reach_controller_law_processor_observer(tmp_path) -> None:
    path = _rig(tmp_path, {'restitution': 0.74})
    out = _calibrated_overrides('buehgler', tmp_path, path)
    arm = str((tmp_path / 'arm_calibrated.yaml').resolve())
    assert f'torque_controller.datasheet={arm}' in out
    assert f'mirror_law.datasheet={arm}' in out
    assert 'ball_observer.restitution=0.74' in out
    assert f'mirror_law.kappa0={kappa0_for_restitution(0.74)}' in out
    pose = next(o for o in out if o.startswith('stereo_processor.camera_pose='))
    assert yaml.safe_load(pose.split('=', 1)[1]) == [0.1, -2.2, 0.9, -0.7, 0.03, -0.03, 0.67]
    assert not any('kappa0' in o for o in _calibrated_overrides('buehgler', tmp_path, None))


def test_wall_files_reach_the_wall_law_too(tmp_path) -> None:
    path = _rig(tmp_path, {'restitution': 0.75, 'wall_restitution': 0.9})
    out = _calibrated_overrides('wall_arm', tmp_path, path)
    for name in ('ball_observer.restitution=0.75', 'wall_law.restitution=0.75',
                 'ball_observer.wall_restitution=0.9', 'wall_law.wall_restitution=0.9'):
        assert name in out
    assert len(out) == len(set(out))


def test_table_has_a_row_per_run() -> None:
    rows = {'buehgler': [RowScores('nominal', [3.0, 4.0, 40.0], 30.0, 20, 3, 4.2, None, 20.0, 60),
                         RowScores('calibrated', [0.1, 0.3, 0.5], 1.5, 25, 0, 0.4, None, 20.0,
                                   60)],
            'wall_arm': [RowScores('calibrated', [0.2] * 5, None, 23, 0, None, (0.5, 0.9), 15.0,
                                   300),
                         RowScores('nominal_rig', [0.2] * 5, 1.2, 23, 0, None, (0.4, 0.3), 15.0,
                                   300, rig='nominal')]}
    lines = table(rows)
    assert len(lines) == 6
    assert lines[5].startswith('| wall, nominal, nominal files | ')
    assert '| one_ball, perturbed, nominal | [3.0, 4.0, 40.0] | 30.00 | 20 | 3 | 4.20 | - |' \
        in lines[2]
    assert '(0.50, 0.90)' in lines[4] and '| - |' in lines[4]


def test_truth_files_are_the_simulated_rig(tmp_path) -> None:
    """The control row's files: the rig's own arm file, its moved camera pair's left optical frame
    (moved off the nominal pose), the simulator's restitutions; the wiring takes them."""
    from pathlib import Path

    import numpy as np

    import juggler_bringup
    from juggler_bringup.calibrate import main as calibrate
    from juggler_bringup.calibration_proof import write_truth_files

    rig = tmp_path / 'rig'
    assert calibrate(['perturb', '--robot', 'wall_arm', '--output-dir', str(rig)]) == 0
    files = write_truth_files('wall_arm', rig)
    assert (files / 'arm_calibrated.yaml').read_text() == (rig / 'arm_truth.yaml').read_text()
    pose = yaml.safe_load((files / 'cameras.yaml').read_text())
    pose = pose['stereo_processor']['ros__parameters']['camera_pose']
    scenario = yaml.safe_load((Path(juggler_bringup.__file__).parent / 'scenarios' / 'wall.yaml')
                              .read_text(encoding='utf-8'))
    nominal = scenario['parameters']['stereo_processor']['ros__parameters']['camera_pose']
    # the pair's centre moved 5 cm and turned 2 deg: its left camera 43.6 mm, as `calibrate
    # cameras` measured the nominal pose's error on this rig (docs/calibration.md)
    assert np.linalg.norm(np.subtract(pose[:3], nominal[:3])) == pytest.approx(0.0436, abs=5e-4)
    assert yaml.safe_load((files / 'restitution.yaml').read_text()) == {
        'ball_observer': {'ros__parameters': {'restitution': 0.75, 'wall_restitution': 0.91}}}
    out = _calibrated_overrides('wall_arm', files, files / 'restitution.yaml')
    assert 'wall_law.restitution=0.75' in out
