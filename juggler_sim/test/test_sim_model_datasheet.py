"""(a) The MJCF of the Buehgler arm agrees with the controller's datasheet and with eq. (5)."""

import mujoco
import numpy as np
import pytest

from juggler_description.buehgler_kinematics import (
    gripper_frame,
    inverse_kinematics,
    load_arm_datasheet,
    paddle_normal,
    paddle_point,
)
from juggler_sim.scene import BUEHGLER, SceneOptions, build_model

SHEET = load_arm_datasheet()
G = SHEET.geometry


@pytest.fixture(scope='module')
def model():
    return build_model(SceneOptions(n_balls=1, cameras=False))


def random_configs(n=50, seed=1):
    lo = np.array(SHEET.joints.position_min)
    hi = np.array(SHEET.joints.position_max)
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 3))


def forward(model, q):
    d = mujoco.MjData(model)
    d.qpos[:3] = q
    mujoco.mj_kinematics(model, d)
    return d


def test_eq5_matches_mujoco_sites(model):
    s2c = 0.5 * (G.paddle_s2_min + G.paddle_s2_max)
    grip, centre = model.site('gripper').id, model.site('paddle_center').id
    for q in random_configs():
        d = forward(model, q)
        H = gripper_frame(q)
        assert np.max(np.abs(d.site_xpos[grip] - H[:3, 3])) < 1e-9
        assert np.max(np.abs(d.site_xmat[grip].reshape(3, 3) - H[:3, :3])) < 1e-9
        assert np.max(np.abs(d.site_xpos[centre] - paddle_point(q, s2c))) < 1e-9
        assert np.max(np.abs(d.site_xmat[grip].reshape(3, 3)[:, 0] - paddle_normal(q))) < 1e-9


def test_paddle_surface_is_the_plane_x_dg(model):
    """The paddle box's top face is x = dg of the gripper frame, spanning s2 and the width."""
    g = model.geom('paddle')
    assert model.body(int(g.bodyid[0])).name == 'link3'
    half = g.size
    assert g.pos[0] + half[0] == pytest.approx(G.dg, abs=1e-12)
    assert 2 * half[0] == pytest.approx(G.paddle_thickness, abs=1e-12)
    assert g.pos[2] - half[2] == pytest.approx(G.paddle_s2_min, abs=1e-12)
    assert g.pos[2] + half[2] == pytest.approx(G.paddle_s2_max, abs=1e-12)
    assert 2 * half[1] == pytest.approx(G.paddle_width, abs=1e-12)
    assert g.pos[1] == 0.0 and np.allclose(g.quat, [1, 0, 0, 0])


def test_inverse_kinematics_lands_on_the_mujoco_paddle(model):
    centre = model.site('paddle_center').id
    s2c = 0.5 * (G.paddle_s2_min + G.paddle_s2_max)
    for q in random_configs(20, seed=2):
        b = forward(model, q).site_xpos[centre].copy()
        q1, q2, s2 = inverse_kinematics(b, q[2])
        d = forward(model, [q1, q2, q[2]])
        H = d.site_xmat[model.site('gripper').id].reshape(3, 3)
        p = d.site_xpos[model.site('gripper').id] + G.dg * H[:, 0] + s2 * H[:, 2]
        assert np.allclose(p, b, atol=1e-9)
        assert s2 == pytest.approx(s2c, abs=1e-9)


def test_inertials_limits_damping_torques_match_datasheet(model):
    for name, link in zip(('link1', 'link2', 'link3'), SHEET.links):
        b = model.body(name)
        assert b.mass[0] == link.mass
        assert np.array_equal(b.ipos, link.com)
        assert np.array_equal(b.inertia, link.inertia)
        assert np.allclose(b.iquat, [1, 0, 0, 0])
    J = SHEET.joints
    assert tuple(BUEHGLER.joint_names) == tuple(J.names)
    for i, name in enumerate(J.names):
        j = model.joint(name)
        assert j.type == mujoco.mjtJoint.mjJNT_HINGE
        assert j.limited and np.array_equal(j.range, [J.position_min[i], J.position_max[i]])
        assert model.dof_damping[j.dofadr[0]] == J.damping[i]
        a = model.actuator(name)
        assert a.trntype == mujoco.mjtTrn.mjTRN_JOINT and a.trnid[0] == j.id
        assert a.gear[0] == 1.0
        assert np.array_equal(a.ctrlrange, [-J.torque_max[i], J.torque_max[i]])
        assert a.ctrllimited
    # joint frames: joint1 about world z at the origin, joint2 about y at (0, d2, 0) in link1
    assert np.array_equal(model.joint('joint1').axis, [0, 0, 1])
    assert np.array_equal(model.joint('joint2').axis, [0, 1, 0])
    assert np.array_equal(model.joint('joint3').axis, [0, 0, 1])
    assert np.array_equal(model.body('link2').pos, [0, G.d2, 0])
    assert model.opt.timestep == 0.001
    assert np.array_equal(model.opt.gravity, [0, 0, -9.81])
