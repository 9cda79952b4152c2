"""Shared helpers for the juggler_sim core tests (not a conftest: `from conftest import` would
clash with the other packages' conftest modules when the whole repo is collected)."""

import numpy as np

from juggler_sim.world import SimWorld

# PD gains of the test-only joint servo (N m / rad, N m s / rad)
KP = np.array([300.0, 300.0, 60.0])
KD = np.array([30.0, 30.0, 3.0])


def servo_torque(world: SimWorld, q_ref, qd_ref=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Gravity/Coriolis feed-forward (MuJoCo's own bias forces) plus PD to (q_ref, qd_ref)."""
    js = world.joint_state()
    bias = world.data.qfrc_bias[world._arm_dof]
    return bias + KP * (np.asarray(q_ref) - js.q) + KD * (np.asarray(qd_ref) - js.qd)


def paddle_frame(world: SimWorld):
    """(origin, x = paddle normal, z = major axis) of the gripper frame from MuJoCo."""
    d = world.data
    site = world.model.site('gripper').id
    R = d.site_xmat[site].reshape(3, 3)
    return d.site_xpos[site].copy(), R[:, 0].copy(), R[:, 2].copy()
