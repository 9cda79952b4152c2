"""The simulated arm's true dynamics from a parameter file, whatever the controller is told. No ROS.

A calibration is only proven against a rig that is not what the nominal files say. This applies a
file in the controller's datasheet format (``juggler_control/config/*.yaml``, e.g. one written by
``juggler calibrate perturb``) to a compiled MuJoCo model: each link's mass, centre of mass and
principal inertia (diagonal in the link frame, so the inertial frame's rotation becomes the
identity), and per joint the viscous damping and the Coulomb friction (``coulomb``, MuJoCo's
``frictionloss``). Body names: the Buehgler datasheet's ``link1..3`` are the MJCF bodies of the
same name; the wall arm's ``joint1..joint6`` are bodies ``link1..link6`` and ``racket`` is
``racket``.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import yaml

#: datasheet link key -> MJCF body, per robot
_BODIES = {
    'buehgler': {'link1': 'link1', 'link2': 'link2', 'link3': 'link3'},
    'wall_arm': {f'joint{i}': f'link{i}' for i in range(1, 7)} | {'racket': 'racket'},
}


def apply_arm_parameters(model: mujoco.MjModel, robot: str, joint_names: tuple[str, ...],
                         path: str | Path) -> None:
    """Overwrite the model's arm inertials and joint friction with those in the file at ``path``."""
    if robot not in _BODIES:
        raise ValueError(f'no arm parameter mapping for robot {robot!r} (known: {sorted(_BODIES)})')
    raw = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    for key, spec in raw['links'].items():
        body = model.body(_BODIES[robot][key]).id
        inertia = np.asarray(spec['inertia'], dtype=float)
        if float(spec['mass']) <= 0.0 or inertia.shape != (3,) or np.any(inertia <= 0.0):
            raise ValueError(
                f"{path}: link {key} needs a positive mass and 3 positive principal inertias"
            )
        model.body_mass[body] = float(spec['mass'])
        model.body_ipos[body] = np.asarray(spec['com'], dtype=float)
        model.body_iquat[body] = [1.0, 0.0, 0.0, 0.0]
        model.body_inertia[body] = inertia
    joints = raw['joints'] if robot == 'buehgler' else raw['actuators']
    dofs = [model.jnt_dofadr[model.joint(name).id] for name in joint_names]
    model.dof_damping[dofs] = np.asarray(joints['damping'], dtype=float)
    model.dof_frictionloss[dofs] = np.asarray(joints.get('coulomb', [0.0] * len(dofs)), dtype=float)


__all__ = ['apply_arm_parameters']
