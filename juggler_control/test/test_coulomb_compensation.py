"""Coulomb friction in the controllers: the parameter file's Fc as Fc tanh(qd_ref / v_s), and what
it buys on an arm that has the friction (the numpy plant, the perturbed Buehgler)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from juggler_control.arm_dynamics import ArmDynamics
from juggler_control.arm_parameter_file import load_arm_model, write_parameter_file
from juggler_control.arm_plant import ArmPlant
from juggler_control.computed_torque import ComputedTorqueController
from juggler_control.coulomb_friction import coulomb_compensation, coulomb_torque
from juggler_control.task_space_control import TaskSpaceController
from juggler_description.buehgler_kinematics import load_arm_datasheet
from juggler_description.wall_arm_kinematics import load_wall_arm, racket_jacobian, racket_pose

FC = np.array([1.2, 1.2, 0.3])


def test_smoothed_sign() -> None:
    v = np.array([-1.0, -0.05, 0.0, 0.05, 0.15, 1.0])
    tau = coulomb_torque(np.full(6, 2.0), v, 0.05)
    np.testing.assert_allclose(tau, 2.0 * np.tanh(v / 0.05))
    assert tau[2] == 0.0 and tau[-1] == pytest.approx(2.0) and tau[4] > 0.99 * 2.0
    with pytest.raises(ValueError, match='positive velocity'):
        coulomb_torque(FC, np.zeros(3), 0.0)
    np.testing.assert_allclose(coulomb_compensation(FC, np.array([0.1, 0.0, -0.1]),
                                                    np.array([0.0, 0.01, 0.01]), 0.05, 10.0),
                               FC * np.tanh(np.array([0.1, 0.1, 0.0]) / 0.05), atol=1e-12)
    with pytest.raises(ValueError, match='error rate'):
        coulomb_compensation(FC, np.zeros(3), np.zeros(3), 0.05, -1.0)


def test_computed_torque_adds_the_feedforward_at_the_reference_velocity() -> None:
    plain = ComputedTorqueController()
    with_fc = ComputedTorqueController(coulomb=FC, coulomb_smoothing=0.05)
    q, qd = np.array([0.3, -1.2, 0.2]), np.array([0.4, -0.3, 0.0])
    q_ref, qd_ref, qdd_ref = q + 0.01, np.array([0.5, -0.02, 0.0]), np.array([1.0, 2.0, 3.0])
    diff = with_fc.torque(q, qd, q_ref, qd_ref, qdd_ref) - plain.torque(q, qd, q_ref, qd_ref,
                                                                       qdd_ref)
    # at qd_ref + lambda (q_ref - q), lambda the default 10 /s; the measured velocity not at all
    np.testing.assert_allclose(diff, FC * np.tanh((qd_ref + 10.0 * 0.01) / 0.05), atol=1e-12)
    assert with_fc.torque(q, qd + 1.0, q_ref, qd_ref, qdd_ref)[2] - plain.torque(
        q, qd + 1.0, q_ref, qd_ref, qdd_ref)[2] == pytest.approx(diff[2], abs=1e-12)
    # a joint at rest in the reference but behind it gets the friction toward it; with the error
    # rate 0, none (the reference velocity alone)
    assert diff[2] == pytest.approx(FC[2] * math.tanh(0.1 / 0.05)) and diff[2] > 0.0
    rate0 = ComputedTorqueController(coulomb=FC, coulomb_error_rate=0.0)
    assert (rate0.torque(q, qd, q_ref, qd_ref, qdd_ref)
            - plain.torque(q, qd, q_ref, qd_ref, qdd_ref))[2] == pytest.approx(0.0, abs=1e-12)
    # pd_only stays PD + gravity
    np.testing.assert_allclose(with_fc.torque(q, qd, q_ref, qd_ref, qdd_ref, pd_only=True),
                               plain.torque(q, qd, q_ref, qd_ref, qdd_ref, pd_only=True))
    with pytest.raises(ValueError, match='coulomb needs 3'):
        ComputedTorqueController(coulomb=np.ones(2))


def test_task_space_adds_it_at_the_reference_joint_velocity() -> None:
    arm = load_wall_arm()
    fc = np.array([3.0, 3.0, 1.4, 0.3, 0.3])
    plain, with_fc = TaskSpaceController(arm), TaskSpaceController(replace(arm, coulomb=fc))
    q = np.array([-0.3672, 0.4299, 1.9128, -0.5269, -0.0930])
    qd_ref = np.array([0.2, -0.1, 0.3, 0.0, 0.5])
    xd_d = racket_jacobian(q, arm) @ qd_ref
    x_d, xdd_d = racket_pose(q, arm), np.zeros(5)
    diff = with_fc.torque(q, np.zeros(5), x_d, xd_d, xdd_d) - plain.torque(q, np.zeros(5), x_d,
                                                                          xd_d, xdd_d)
    np.testing.assert_allclose(diff, coulomb_torque(fc, qd_ref), atol=1e-9)
    # a pose error enters through J^-1 as the joint controller's q_ref - q does
    e_q = np.array([0.0, 0.0, 0.0, -0.004, 0.0])   # joint5, at rest in the reference
    x_d = racket_pose(q + e_q, arm)
    diff = with_fc.torque(q, np.zeros(5), x_d, xd_d, xdd_d) - plain.torque(q, np.zeros(5), x_d,
                                                                          xd_d, xdd_d)
    np.testing.assert_allclose(diff, coulomb_compensation(fc, qd_ref, e_q), atol=2e-3)
    assert coulomb_torque(fc, qd_ref)[3] == 0.0 and diff[3] < -0.1


def test_datasheets_read_coulomb(tmp_path) -> None:
    for robot, loader in (('buehgler', load_arm_datasheet), ('wall_arm', load_wall_arm)):
        model = load_arm_model(robot)
        fc = np.linspace(0.1, 0.5, model.dof)
        path = write_parameter_file(model.with_links([j.link for j in model.chain.joints],
                                                     model.damping, fc), tmp_path / f'{robot}.yaml')
        sheet = loader(path)
        got = sheet.joints.coulomb if robot == 'buehgler' else sheet.coulomb
        np.testing.assert_allclose(got, fc)
        nominal = loader()
        got = nominal.joints.coulomb if robot == 'buehgler' else nominal.coulomb
        np.testing.assert_allclose(got, 0.0)


def _track(controller: ComputedTorqueController, plant: ArmPlant, duration: float) -> np.ndarray:
    """Joint 3's RMS error (rad) over a sine on every joint, 500 Hz, torque held per period."""
    dt, errors = 0.002, []
    for k in range(int(duration / dt)):
        t = k * dt
        w = 2.0 * math.pi * 0.8
        q_ref = plant_start + 0.3 * np.sin(w * t) * np.array([1.0, 0.5, 1.0])
        qd_ref = 0.3 * w * np.cos(w * t) * np.array([1.0, 0.5, 1.0])
        qdd_ref = -0.3 * w * w * np.sin(w * t) * np.array([1.0, 0.5, 1.0])
        errors.append(q_ref - plant.q)
        plant.step(controller.torque(plant.q, plant.qd, q_ref, qd_ref, qdd_ref), dt)
    return np.sqrt(np.mean(np.square(errors[100:]), axis=0))


plant_start = np.array([0.0, -0.5 * math.pi, 0.0])


def test_compensation_removes_the_friction_error_on_an_arm_that_has_it() -> None:
    """The nominal Buehgler with Coulomb friction FC: the controller told FC tracks joint 3 several
    times better than the one that is not (the rest is the smoothing and the held torque)."""
    model = load_arm_model('buehgler')
    truth = model.with_links([j.link for j in model.chain.joints], model.damping, FC)
    sheet = load_arm_datasheet()
    errs = {}
    for label, fc in (('without', None), ('with', FC)):
        ctrl = ComputedTorqueController(ArmDynamics(sheet), sheet.joints, coulomb=fc)
        errs[label] = _track(ctrl, ArmPlant(truth, plant_start), 2.0)
    assert errs['with'][2] < 0.2 * errs['without'][2]
    assert np.all(errs['with'] < errs['without'])
