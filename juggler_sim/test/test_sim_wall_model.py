"""The wall arm's MJCF agrees with its datasheet (juggler_description config/wall_arm.yaml):
inertials, limits, damping, torque limits and the racket pose of eq. (2) vs wall_arm_kinematics at
random configurations. (The dynamics of eq. (1) against MuJoCo are control's test,
juggler_control/test/test_arm_dynamics_vs_mujoco.py.)"""

# juggler_sim first: it selects the headless GL backend (MUJOCO_GL) before mujoco is imported, which
# later rendering tests in the same process need
from juggler_sim.scene import WALL_ARM, SceneOptions, build_model, get_robot  # isort: skip
from juggler_sim.world import SimWorld  # isort: skip

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from juggler_description.serial_chain import SerialChain, tool_frame  # noqa: E402
from juggler_description.wall_arm_kinematics import default_wall_arm, racket_frame  # noqa: E402

ARM = default_wall_arm()
LINK_BODIES = {'joint1': 'link1', 'joint2': 'link2', 'joint3': 'link3', 'joint4': 'link4',
               'joint5': 'link5', 'joint6': 'link6'}


@pytest.fixture(scope='module')
def model():
    return build_model(SceneOptions(robot='wall_arm', n_balls=1, cameras=False))


def random_configs(n=50, seed=1):
    return np.random.default_rng(seed).uniform(ARM.position_min, ARM.position_max, size=(n, 5))


def arm_index(model):
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in ARM.names])
    dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in ARM.names])
    return qadr, dof


def test_registered_with_five_actuated_joints_j4_welded(model):
    assert get_robot('wall_arm') is WALL_ARM
    assert WALL_ARM.joint_names == ARM.names == ('joint1', 'joint2', 'joint3', 'joint5', 'joint6')
    assert model.nu == 5 and model.nq == 5 + 7
    with pytest.raises(KeyError):
        model.joint('joint4')                     # J4 is a fixed weld, not a joint
    assert model.body('link4').jntnum[0] == 0
    categories = dict(WALL_ARM.surface_categories)
    assert categories == {'racket': 'racket', 'wall': 'wall', 'floor': 'floor'}


def test_inertials_limits_damping_torques_match_datasheet(model):
    import yaml

    from juggler_description.wall_arm_kinematics import DATASHEET_PATH
    raw = yaml.safe_load(DATASHEET_PATH.read_text())
    for joint, body in list(LINK_BODIES.items()) + [('racket', 'racket')]:
        link, b = raw['links'][joint], model.body(body)
        assert b.mass[0] == link['mass'], body
        assert np.array_equal(b.ipos, link['com']), body
        assert np.array_equal(b.inertia, link['inertia']), body
        assert np.allclose(b.iquat, [1, 0, 0, 0]), body
    for i, name in enumerate(ARM.names):
        j = model.joint(name)
        assert j.type == mujoco.mjtJoint.mjJNT_HINGE and j.limited
        assert np.array_equal(j.range, [ARM.position_min[i], ARM.position_max[i]])
        assert model.dof_damping[j.dofadr[0]] == ARM.damping[i]
        assert model.dof_armature[j.dofadr[0]] == 0.0
        a = model.actuator(name)
        assert a.trntype == mujoco.mjtTrn.mjTRN_JOINT and a.trnid[0] == j.id and a.gear[0] == 1.0
        assert a.ctrllimited and np.array_equal(
            a.ctrlrange, [-ARM.torque_max[i], ARM.torque_max[i]]
        )
    for spec in raw['joints']:
        assert np.array_equal(model.body(LINK_BODIES[spec['name']]).pos, spec['offset'])
        if spec['name'] in ARM.names:
            assert np.array_equal(model.joint(spec['name']).axis, spec['axis'])
    assert model.opt.timestep == 0.001 and np.array_equal(model.opt.gravity, [0, 0, -9.81])


def test_racket_plate_and_wall_geometry(model):
    g = model.geom('racket')
    assert model.body(int(g.bodyid[0])).name == 'racket'
    assert np.allclose(
        2 * g.size, [ARM.racket_side, ARM.racket_side, ARM.racket_thickness], atol=1e-15
    )
    assert np.array_equal(g.pos, [0, 0, 0]) and np.allclose(g.quat, [1, 0, 0, 0])
    assert model.site('racket_surface').pos[2] == pytest.approx(ARM.racket_thickness / 2, abs=1e-15)
    w = model.geom('wall')
    assert w.type == mujoco.mjtGeom.mjGEOM_PLANE and w.pos[0] == ARM.wall_distance
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    assert np.allclose(
        d.geom_xmat[w.id].reshape(3, 3)[:, 2], [-1, 0, 0], atol=1e-15
    )  # faces the arm


def test_racket_pose_matches_eq2_kinematics(model):
    qadr, _ = arm_index(model)
    centre, flange = model.site('racket_center').id, model.site('flange').id
    d = mujoco.MjData(model)
    for q in random_configs():
        d.qpos[qadr] = q
        mujoco.mj_kinematics(model, d)
        r, p = racket_frame(q, ARM)
        assert np.max(np.abs(d.site_xpos[centre] - p)) < 1e-9
        assert np.max(np.abs(d.site_xmat[centre].reshape(3, 3) - r)) < 1e-9
        chain_flange = tool_frame(SerialChain(ARM.chain.joints), q)   # the chain without the tool
        assert np.max(np.abs(d.site_xpos[flange] - chain_flange[1])) < 1e-9
        assert np.max(np.abs(d.site_xmat[flange].reshape(3, 3) - chain_flange[0])) < 1e-9


def test_world_starts_in_the_home_pose_with_the_racket_level_under_the_ball():
    from juggler_description.wall_arm_kinematics import racket_pose
    world = SimWorld(SceneOptions(robot='wall_arm'))
    x = racket_pose(world.joint_state().q, ARM)
    assert x[:3] == pytest.approx([0.65, -0.25, 0.35 - 0.0215], abs=2e-4)
    assert np.max(np.abs(x[3:])) < 1e-3
    ball = world.ball_states().positions[0]
    assert ball[:2] == pytest.approx(x[:2], abs=2e-4) and ball[2] > 0.6
