"""juggler calibrate through its command line: a perturbed simulated rig, arm identification on the
in-process MuJoCo arm, camera registration from a marker file, and the refusals."""

import numpy as np
import yaml

from juggler_bringup import calibrate
from juggler_control.arm_parameter_file import load_arm_model
from juggler_control.base_parameters import base_parameters
from juggler_interfaces.conversions import pose_matrix
from juggler_vision.camera_registration import pose_difference
from juggler_vision.synthetic import make_rig
from juggler_vision.triangulation import project


def test_perturbed_rig_and_arm_calibration(tmp_path):
    assert calibrate.main(['perturb', '--robot', 'buehgler', '--output-dir', str(tmp_path)]) == 0
    truth_file = tmp_path / 'arm_truth.yaml'
    overrides = (tmp_path / 'sim_overrides.txt').read_text().split()
    assert f'juggler_sim.arm_parameters={truth_file.resolve()}' in overrides
    assert 'juggler_sim.restitution=0.75' in overrides
    out = tmp_path / 'calibrated.yaml'
    assert calibrate.main(['arm', '--robot', 'buehgler', '--simulate', '--sim-arm', str(truth_file),
                           '--duration', '12', '--output', str(out)]) == 0
    nominal, truth, calibrated = (load_arm_model('buehgler', p) for p in (None, truth_file, out))
    base = base_parameters(nominal.chain)

    def error(model):
        return np.linalg.norm(base.of(model.theta()) - base.of(truth.theta()))

    assert error(calibrated) < 0.05 * error(nominal)
    assert 'held-out torque RMS' in out.read_text()


def test_arm_needs_data_and_writes_an_excitation(tmp_path):
    assert calibrate.main(['arm', '--output', str(tmp_path / 'x.yaml')]) == 2
    exc = tmp_path / 'exc.npz'
    assert (
        calibrate.main(
            ["arm", "--write-excitation", str(exc), "--output", str(tmp_path / "x.yaml")]
        )
        == 0
    )
    data = np.load(exc)
    model = load_arm_model('buehgler')
    assert np.all(data['q'] >= model.position_min) and np.all(data['q'] <= model.position_max)
    assert np.abs(data['qd'][0]).max() < 1e-9
    assert not (tmp_path / 'x.yaml').exists()


def test_cameras_from_a_marker_file(tmp_path):
    _, p_left, p_right, _ = make_rig()
    truth = pose_matrix([2.8, -1.0, 1.5, 0.57922593, 0.57922593, -0.4055827, -0.4055827])
    rng = np.random.default_rng(0)
    world = rng.uniform([-0.4, -0.2, 0.2], [0.4, 0.6, 0.8], (60, 3))
    inv = np.linalg.inv(truth)
    points = {'world': world.tolist(), 'p_left': p_left.tolist(), 'p_right': p_right.tolist(),
              'left': [project(p_left @ inv, x).tolist() for x in world],
              'right': [project(p_right @ inv, x).tolist() for x in world]}
    (tmp_path / 'points.yaml').write_text(yaml.safe_dump(points))
    out = tmp_path / 'cameras.yaml'
    assert (
        calibrate.main(["cameras", "--points", str(tmp_path / "points.yaml"), "--output", str(out)])
        == 0
    )
    pose = yaml.safe_load(out.read_text())['stereo_processor']['ros__parameters']['camera_pose']
    dist, angle = pose_difference(pose_matrix(pose), truth)
    assert dist < 1e-6 and angle < 1e-5
    points['world'] = points['world'][:3]
    (tmp_path / 'points.yaml').write_text(yaml.safe_dump(points))
    assert (
        calibrate.main(["cameras", "--points", str(tmp_path / "points.yaml"), "--output", str(out)])
        == 3
    )
