"""Camera registration from the striker's marker: the marker where the description says, drawn only
when asked, a pose tour the arm can follow, and a moved rig found from images + joint states."""

from __future__ import annotations

import numpy as np
import pytest

from juggler_bringup.calibrate import _camera_to_world, simulate_excitation
from juggler_bringup.marker_calibration import (
    PoseTour,
    marker_observations,
    plan_marker_poses,
    triangulation_rms,
)
from juggler_control.arm_parameter_file import load_arm_model
from juggler_description.calibration_marker import MARKER_SITE, marker_normal, marker_position
from juggler_sim.scene import SceneOptions, build_model, get_robot
from juggler_sim.stereo_geometry import StereoGeometry
from juggler_sim.stereo_rig import NO_NOISE, StereoRenderer
from juggler_sim.world import SimWorld
from juggler_vision.camera_registration import pose_difference, register_stereo


@pytest.mark.parametrize('robot', ['buehgler', 'wall_arm'])
def test_the_robot_file_marker_is_where_the_datasheet_puts_it(robot: str) -> None:
    import mujoco  # after juggler_sim chose the GL backend (MUJOCO_GL) for the renderer tests

    model = build_model(SceneOptions(robot=robot, cameras=False))
    data = mujoco.MjData(model)
    names = get_robot(robot).joint_names
    rng = np.random.default_rng(0)
    arm = load_arm_model(robot)
    for _ in range(5):
        q = rng.uniform(arm.position_min, arm.position_max)
        for name, v in zip(names, q):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = v
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.site(MARKER_SITE).xpos, marker_position(robot, q),
                                   atol=1e-9)
    assert model.site(MARKER_SITE).size[0] == pytest.approx(0.015)


@pytest.fixture(scope='module')
def renderer():
    """One renderer for the module (a GL context per test is slow, and EGL refuses many)."""
    with StereoRenderer(SceneOptions(robot='buehgler'), noise=NO_NOISE) as r:
        yield r


def test_marker_drawn_only_when_asked(renderer) -> None:
    q = np.array([0.3, -1.2, 0.2])
    renderer.show_marker(False)
    assert renderer.render_pair(q, None).left.max() == 0
    renderer.show_marker(True)
    frame = renderer.render_pair(q, None)
    uv = renderer.geometry.project(marker_position('buehgler', q)[None], 'left')[0]
    rows, cols = np.nonzero(frame.left > 128)
    assert abs(cols.mean() - uv[0]) < 0.5 and abs(rows.mean() - uv[1]) < 0.5


def test_pose_tour_is_rest_to_rest_within_the_speed() -> None:
    poses = np.array([[0.0, -1.0, 0.0], [1.0, -1.5, 0.5], [0.5, -1.2, -0.3]])
    tour = PoseTour.through(poses, hold=0.5, speed=1.5)
    t = np.arange(0.0, tour.duration, 0.001)
    q, qd, qdd = tour.sample(t)
    assert np.abs(qd).max() <= 1.5 + 1e-6
    for pose, start in zip(poses, tour.starts):
        hold = (t >= start) & (t <= start + tour.hold)
        np.testing.assert_allclose(q[hold], np.broadcast_to(pose, q[hold].shape), atol=1e-9)
        np.testing.assert_allclose(qd[hold], 0.0, atol=1e-9)
    assert np.abs(np.diff(q, axis=0)).max() < 2e-3       # continuous
    np.testing.assert_allclose(np.gradient(q[:, 0], t)[5:-5], qd[5:-5, 0], atol=2e-3)


def test_planned_poses_face_both_nominal_cameras() -> None:
    poses = plan_marker_poses('wall_arm', 12, seed=3)
    geometry = StereoGeometry(get_robot('wall_arm').stereo)
    for q in poses:
        p, n = marker_position('wall_arm', q), marker_normal('wall_arm', q)
        for cam, side in zip(geometry.cameras, ('left', 'right')):
            to_cam = cam.position - p
            assert n @ to_cam >= 0.5 * np.linalg.norm(to_cam)
            u, v = geometry.project(p[None], side)[0]
            assert 40 <= u <= cam.width - 40 and 40 <= v <= cam.height - 40


def test_rig_registered_from_images_and_joint_states(renderer) -> None:
    """Noise-free render of 16 poses of the Buehgler's marker (the arm driven there under
    computed torque, the joint states recorded): the registration, which starts from PnP and not
    from any assumed pose, finds the rendering pair to millimetres; a pose 5 cm off
    triangulates ten times worse."""
    renderer.show_marker(True)
    world = SimWorld(SceneOptions(robot='buehgler', n_balls=1, cameras=False))
    tour = PoseTour.through(plan_marker_poses('buehgler', 16, seed=1), hold=0.35)
    t, q, _, _ = simulate_excitation(world, load_arm_model('buehgler'), tour)
    obs = marker_observations('buehgler', tour, t, q, renderer, frames=1)
    assert len(obs.world) >= 14
    reg = register_stereo(obs.world, obs.left, obs.right, obs.p_left, obs.p_right)
    truth = _camera_to_world(StereoGeometry(get_robot('buehgler').stereo))
    dist, angle = pose_difference(reg.camera_to_world, truth)
    assert dist < 5e-3 and angle < 0.1
    off = truth.copy()
    off[:3, 3] += [0.03, -0.03, 0.03]
    assert triangulation_rms(obs, reg.camera_to_world) < 0.1 * triangulation_rms(obs, off)
