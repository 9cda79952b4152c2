"""A deliberately wrong arm: the nominal datasheet with masses, coms, inertias and friction changed.

Used to build a simulated rig that is not what the controller's files say (issue 13): every link's
mass and its three second moments about the com are scaled by independent factors in
[1 - spread, 1 + spread] (second moments, not principal inertias, so the result stays physically
realisable), its com moved by up to ``com_shift`` per axis, and viscous and Coulomb friction set per
joint. Reproducible from ``seed``. No ROS imports.
"""

from __future__ import annotations

import numpy as np

from juggler_control.arm_parameter_file import ArmModel
from juggler_description.serial_chain import RigidBody

Array = np.ndarray


def perturbed_arm(nominal: ArmModel, seed: int = 13, spread: float = 0.25, com_shift: float = 0.01,
                  damping: Array | None = None, coulomb: Array | None = None) -> ArmModel:
    """The nominal arm with each link's mass, second moments and com perturbed; friction replaced.

    ``damping`` (N m s / rad) and ``coulomb`` (N m) default to 3x the nominal viscous friction plus
    0.05 N m, and 2 % of each joint's torque limit.
    """
    rng = np.random.default_rng(seed)
    links = []
    for joint in nominal.chain.joints:
        body = joint.link
        principal = np.diag(np.asarray(body.inertia, dtype=float))
        second = 0.5 * principal.sum() - principal
        second = second * rng.uniform(1.0 - spread, 1.0 + spread, 3)
        mass = body.mass * rng.uniform(1.0 - spread, 1.0 + spread)
        com = np.asarray(body.com, dtype=float) + rng.uniform(-com_shift, com_shift, 3)
        links.append(RigidBody(float(mass), com, np.diag(second.sum() - second)))
    damping = 3.0 * nominal.damping + 0.05 if damping is None else np.asarray(damping, dtype=float)
    coulomb = 0.02 * nominal.torque_max if coulomb is None else np.asarray(coulomb, dtype=float)
    return nominal.with_links(links, damping, coulomb)


__all__ = ['perturbed_arm']
