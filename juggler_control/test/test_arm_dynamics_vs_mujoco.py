"""The controller's Lagrangian models against MuJoCo on the robots' MJCF files
(juggler_description): M(q), the bias C qd + g and the joint damping of the Buehgler (ArmDynamics)
and of the wall arm
(eq. 1 of Nakashima et al., SerialChainDynamics)."""

from __future__ import annotations

import numpy as np

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.impact_model import GRAVITY
from juggler_control.task_space_control import wall_arm_dynamics
from juggler_description.float_chain import float_chain
from juggler_description.robot_models import robot_model_path
from juggler_description.wall_arm_kinematics import default_wall_arm

MJCF = robot_model_path('buehgler')


def _mujoco():
    """MuJoCo, imported when a test runs: importing it at collection, before juggler_sim chose
    the headless GL backend, would break the rendering tests of the same pytest process."""
    import mujoco
    return mujoco


def arm_dofs(model) -> np.ndarray:
    return np.array([model.jnt_dofadr[model.joint(f'joint{i}').id] for i in (1, 2, 3)])


def assert_matches_mujoco(mujoco, model, data, qpos_adr: np.ndarray, dofs: np.ndarray, dyn,
                          damping: np.ndarray, q: np.ndarray, qd: np.ndarray) -> None:
    """M(q), the bias C qd + g and the damping torque of ``dyn`` equal MuJoCo's at (q, qd)."""
    data.qpos[qpos_adr], data.qvel[dofs] = q, qd
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)  # MuJoCo 4 signature (m, d, dst)
    np.testing.assert_allclose(dyn.mass_matrix(q), full[np.ix_(dofs, dofs)], atol=1e-10)
    # qfrc_bias = C qd + g (MuJoCo keeps passive damping in qfrc_passive).
    np.testing.assert_allclose(dyn.rnea(q, qd, np.zeros(len(q))), data.qfrc_bias[dofs], atol=1e-9)
    np.testing.assert_allclose(-damping * qd, data.qfrc_passive[dofs], atol=1e-12)


def test_mass_matrix_bias_and_damping_match_mujoco() -> None:
    mujoco = _mujoco()
    model = mujoco.MjModel.from_xml_path(str(MJCF))
    data = mujoco.MjData(model)
    dofs = arm_dofs(model)
    qpos_adr = np.array([model.jnt_qposadr[model.joint(f'joint{i}').id] for i in (1, 2, 3)])
    arm = ArmDynamics()
    np.testing.assert_allclose(model.dof_damping[dofs], arm.damping, atol=1e-12)
    np.testing.assert_allclose(
        model.dof_armature[dofs], 0.0, atol=1e-12
    )  # our model has no rotor inertia
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform([-3.0, -2.7, -1.1], [3.0, -0.4, 1.1])
        assert_matches_mujoco(mujoco, model, data, qpos_adr, dofs, arm, arm.damping, q,
                              rng.normal(size=3) * 3.0)


def test_wall_arm_mass_matrix_bias_and_damping_match_serial_chain_dynamics() -> None:
    mujoco = _mujoco()
    arm = default_wall_arm()
    model = mujoco.MjModel.from_xml_path(str(robot_model_path('wall_arm')))
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in arm.names])
    dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in arm.names])
    dyn = wall_arm_dynamics(arm)
    d = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for q in np.random.default_rng(2).uniform(arm.position_min, arm.position_max, size=(20, 5)):
        assert_matches_mujoco(mujoco, model, d, qadr, dof, dyn, arm.damping, q,
                              rng.normal(size=5) * 2.0)


class _FloatPath:
    """The plain-float model (``float_chain``: composite-rigid-body M, float RNEA) as
    ``assert_matches_mujoco`` takes a model; the numpy hardware driver integrates it."""

    def __init__(self, chain) -> None:
        self.fc = float_chain(chain)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return np.array(self.fc.mass_matrix(q))

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return np.array(self.fc.rnea(q, qd, qdd, GRAVITY))


def test_float_forward_dynamics_matches_mujoco() -> None:
    """Both arms: M and the bias of the float path equal MuJoCo's, and its forward dynamics is
    MuJoCo's unconstrained acceleration (qacc_smooth) under an applied joint torque."""
    mujoco = _mujoco()
    wall, arm = default_wall_arm(), ArmDynamics()
    for robot, chain, damping, names in (
            ('buehgler', arm.chain, arm.damping, ('joint1', 'joint2', 'joint3')),
            ('wall_arm', wall.chain, wall.damping, wall.names)):
        model = mujoco.MjModel.from_xml_path(str(robot_model_path(robot)))
        data = mujoco.MjData(model)
        qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in names])
        dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in names])
        fast = _FloatPath(chain)
        rng = np.random.default_rng(5)
        for _ in range(20):
            q = rng.uniform(-2.5, 2.5, len(names))
            qd, tau = rng.normal(size=len(names)) * 2.0, rng.normal(size=len(names)) * 10.0
            assert_matches_mujoco(mujoco, model, data, qadr, dof, fast, damping, q, qd)
            data.qfrc_applied[:] = 0.0
            data.qfrc_applied[dof] = tau
            mujoco.mj_forward(model, data)
            qdd = fast.fc.forward_dynamics(q, qd, tau, GRAVITY, damping)
            np.testing.assert_allclose(qdd, data.qacc_smooth[dof], rtol=1e-9, atol=1e-9)
            data.qfrc_applied[:] = 0.0
