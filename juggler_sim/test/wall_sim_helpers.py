"""Helpers of the wall-arm tests (not a conftest, see sim_helpers.py): a joint servo for the five
actuated joints and the racket frame as MuJoCo has it."""

import numpy as np

from juggler_sim.world import SimWorld

# PD gains of the test-only joint servo (N m / rad, N m s / rad), joints 1 2 3 5 6
KP = np.array([2000.0, 2000.0, 800.0, 150.0, 100.0])
KD = np.array([60.0, 60.0, 25.0, 4.0, 2.0])


def servo_torque(world: SimWorld, q_ref, qd_ref=np.zeros(5)) -> np.ndarray:
    """Gravity/Coriolis feed-forward (MuJoCo's own bias forces) plus PD to (q_ref, qd_ref)."""
    js = world.joint_state()
    bias = world.data.qfrc_bias[world._arm_dof]
    return bias + KP * (np.asarray(q_ref) - js.q) + KD * (np.asarray(qd_ref) - js.qd)


def racket_surface(world: SimWorld) -> tuple[np.ndarray, np.ndarray]:
    """(centre of the hitting face, face normal z_R) from MuJoCo."""
    d = world.data
    site = world.model.site('racket_surface').id
    return d.site_xpos[site].copy(), d.site_xmat[site].reshape(3, 3)[:, 2].copy()
