"""The controller's arm parameter files (datasheets) as identification sees them. No ROS imports.

Both robots' datasheets (``config/buehgler_arm.yaml``, ``config/wall_arm.yaml``) describe a serial
chain whose links each have a mass, a centre of mass and a principal inertia *diagonal in the link
frame*, plus viscous joint friction. Identification reads one as an :class:`ArmModel` (the chain,
the limits, and the parts it does not fit, such as the wall arm's racket, which is rigid on link 6
and known from its drawing) and writes the fitted links and friction back into a copy of it, so the
output is a file the torque controller loads like the packaged one. Coulomb friction is written as
``coulomb`` next to ``damping`` (N m), which the datasheet loaders ignore if they do not model it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import yaml

from juggler_control.dynamic_regressor import (
    PARAMETERS_PER_LINK,
    body_from_parameters,
    link_parameters,
)
from juggler_description.buehgler_kinematics import DATASHEET_PATH as BUEHGLER_DATASHEET
from juggler_description.buehgler_kinematics import load_arm_datasheet
from juggler_description.serial_chain import Joint, RigidBody, SerialChain
from juggler_description.wall_arm_kinematics import DATASHEET_PATH as WALL_ARM_DATASHEET
from juggler_description.wall_arm_kinematics import load_wall_arm, rigid_body

Array = np.ndarray
ROBOTS = ('buehgler', 'wall_arm')


@dataclass(frozen=True)
class ArmModel:
    """A chain with its own links (``chain``) plus the known rigid parts ``fixed_theta`` adds.

    ``link_keys``: the datasheet's key of each joint's link. The dynamics of the arm are those of
    the chain whose link parameters are ``free + fixed_theta`` (see :meth:`theta`).
    """

    robot: str
    chain: SerialChain
    link_keys: tuple[str, ...]
    names: tuple[str, ...]
    position_min: Array
    position_max: Array
    torque_max: Array
    damping: Array
    coulomb: Array
    fixed_theta: Array
    source: Path

    @property
    def dof(self) -> int:
        return self.chain.dof

    def theta(self) -> Array:
        """Full parameters: the links' standard parameters (fixed parts included), D, Fc."""
        links = (
            np.concatenate([link_parameters(j.link) for j in self.chain.joints]) + self.fixed_theta
        )
        return np.concatenate([links, self.damping, self.coulomb])

    def dynamics_chain(self) -> SerialChain:
        """The chain with the fixed parts lumped into their links (what the torques see)."""
        theta = self.theta()[:-2 * self.dof].reshape(len(self.chain.joints), PARAMETERS_PER_LINK)
        joints = tuple(
            replace(j, link=body_from_parameters(phi)) for j, phi in zip(self.chain.joints, theta)
        )
        return replace(self.chain, joints=joints)

    def with_links(self, links: list[RigidBody], damping: Array, coulomb: Array) -> ArmModel:
        joints = tuple(replace(j, link=b) for j, b in zip(self.chain.joints, links))
        return replace(
            self,
            chain=replace(self.chain, joints=joints),
            damping=np.asarray(damping, float),
            coulomb=np.asarray(coulomb, float),
        )


def _coulomb(raw: dict, n: int) -> Array:
    return np.array(raw.get('coulomb', [0.0] * n), dtype=float)


def load_arm_model(robot: str, path: str | Path | None = None) -> ArmModel:
    """The datasheet of ``robot`` (default: the packaged one) as an :class:`ArmModel`."""
    if robot == 'buehgler':
        source = Path(path) if path else BUEHGLER_DATASHEET
        ds = load_arm_datasheet(source)
        raw = yaml.safe_load(source.read_text(encoding='utf-8'))
        z, y = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
        offsets = (np.zeros(3), np.array([0.0, ds.geometry.d2, 0.0]), np.zeros(3))
        keys = ('link1', 'link2', 'link3')
        joints = tuple(Joint(name, off, axis, rigid_body(raw['links'][key]))
                       for name, off, axis, key in zip(ds.joints.names, offsets, (z, y, z), keys))
        j = ds.joints
        return ArmModel(
            "buehgler",
            SerialChain(joints),
            keys,
            tuple(j.names),
            np.array(j.position_min),
            np.array(j.position_max),
            np.array(j.torque_max),
            np.array(j.damping),
            _coulomb(raw["joints"], 3),
            np.zeros(PARAMETERS_PER_LINK * 3),
            source,
        )
    if robot == 'wall_arm':
        source = Path(path) if path else WALL_ARM_DATASHEET
        arm = load_wall_arm(source)
        raw = yaml.safe_load(source.read_text(encoding='utf-8'))
        keys = tuple(j.name for j in arm.chain.joints)
        # The chain's own links without the racket (load_wall_arm lumps it into link 6).
        joints = tuple(
            replace(j, link=rigid_body(raw["links"][key])) for j, key in zip(arm.chain.joints, keys)
        )
        racket = raw['geometry']['racket']
        plate = rigid_body(raw['links']['racket']).transformed(np.array(racket['rotation'], float),
                                                          np.array(racket['offset'], float))
        fixed = np.zeros(PARAMETERS_PER_LINK * len(joints))
        fixed[-PARAMETERS_PER_LINK:] = link_parameters(plate)
        chain = replace(arm.chain, joints=joints)
        return ArmModel(
            "wall_arm",
            chain,
            keys,
            tuple(arm.names),
            arm.position_min,
            arm.position_max,
            arm.torque_max,
            arm.damping,
            _coulomb(raw["actuators"], len(arm.names)),
            fixed,
            source,
        )
    raise ValueError(f'robot must be one of {ROBOTS}, got {robot!r}')


def check_physical(links: list[RigidBody], damping: Array, coulomb: Array) -> None:
    """Raise ValueError unless every mass is positive, every inertia about its com positive definite
    and physically realisable (each principal moment at most the sum of the other two), and the
    friction coefficients non-negative: the guard before anything is written."""
    for i, body in enumerate(links):
        if not body.mass > 0.0:
            raise ValueError(f'link {i + 1}: mass {body.mass} kg is not positive')
        moments = np.linalg.eigvalsh(np.asarray(body.inertia, dtype=float))
        if not np.all(moments > 0.0):
            raise ValueError(
                f"link {i + 1}: inertia about the com has moments {moments} (not positive definite)"
            )
        if np.any(moments > moments.sum() - moments + 1e-12 * moments.sum()):
            raise ValueError(
                f"link {i + 1}: principal moments {moments} violate the triangle inequality"
            )
    for label, values in (('damping', damping), ('coulomb', coulomb)):
        if np.any(np.asarray(values) < 0.0):
            raise ValueError(f'{label} {list(values)} has a negative coefficient')


def write_parameter_file(model: ArmModel, output: str | Path, header: str = '') -> Path:
    """A copy of the model's source datasheet with its links' mass / com / inertia and the joints'
    damping and coulomb replaced by the model's. Refuses physically impossible parameters."""
    links = [j.link for j in model.chain.joints]
    check_physical(links, model.damping, model.coulomb)
    raw = yaml.safe_load(model.source.read_text(encoding='utf-8'))
    for key, body in zip(model.link_keys, links):
        inertia = np.asarray(body.inertia, dtype=float)
        off = inertia - np.diag(np.diag(inertia))
        if np.max(np.abs(off)) > 1e-9 * max(1e-12, float(np.max(np.abs(inertia)))):
            raise ValueError(
                f"{key}: the datasheet format needs an inertia diagonal in the link frame"
            )
        raw['links'][key] = {'mass': float(body.mass), 'com': [float(v) for v in body.com],
                             'inertia': [float(v) for v in np.diag(inertia)]}
    joints = raw['joints'] if model.robot == 'buehgler' else raw['actuators']
    joints['damping'] = [float(v) for v in model.damping]
    joints['coulomb'] = [float(v) for v in model.coulomb]
    output = Path(output)
    text = yaml.safe_dump(raw, sort_keys=False, default_flow_style=None)
    output.write_text((header + '\n' if header else '') + text, encoding='utf-8')
    return output


__all__ = ['ROBOTS', 'ArmModel', 'check_physical', 'load_arm_model', 'write_parameter_file']
