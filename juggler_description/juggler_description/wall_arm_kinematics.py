"""Kinematics of the wall-juggling arm's racket (Nakashima, Kobayashi & Hayakawa, eqs. 2-3). No ROS.

The racket pose is x_R = [p_R (3), theta_Rx, theta_Ry] (eq. 3), p_R the racket centre in Sigma_B.
Only the face normal n = z_R matters to the ball, so the two angles describe n alone:

    theta_Rx := atan2(n_y, n_z)     (turns e_z about -x: positive tilts the face toward +y)
    theta_Ry := atan2(-n_x, n_z)    (turns e_z about -y: positive tilts the face away from the wall)
    n = (-tan theta_Ry, tan theta_Rx, 1) / norm.

Each is the angle of n's projection onto the (y, z), resp. (x, z), plane, which is what the planar
analyses of the paper (Figs. 4 and 5) use. The signs are the paper's: eq. (12) as printed needs
n_x = -sin theta_Ry in the (x, z) plane, and then theta_Ry_bar = -15 deg tilts the racket toward the
wall at +x, as it must; theta_Rx > 0 toward +y is the sign under which the printed law (26) with
k_yp, k_ytheta > 0 stabilises (see wall_law.py). Geometry: config/wall_arm.yaml.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from juggler_description.float_chain import add, add3, cross, float_chain, sub
from juggler_description.serial_chain import (
    Joint,
    RigidBody,
    SerialChain,
    geometric_jacobian,
    tool_frame,
)

Array = np.ndarray

DATASHEET_PATH = Path(__file__).resolve().parent / 'config' / 'wall_arm.yaml'

#: A seed near the nominal hitting pose (x_bd, y_bd, p_h, theta_Rx = 0, theta_Ry = -15 deg), elbow
#: up.
NOMINAL_SEED = np.array([-0.3672, 0.4299, 1.9128, -0.5269, -0.0930])


@dataclass(frozen=True)
class WallArm:
    """Everything the controller knows about the arm (``config/wall_arm.yaml``)."""

    chain: SerialChain
    racket_side: float
    racket_thickness: float
    wall_distance: float
    names: tuple[str, ...]
    position_min: Array
    position_max: Array
    torque_max: Array
    damping: Array
    #: Coulomb friction per actuator, N m (optional ``coulomb`` in the datasheet; identification
    #: writes it)
    coulomb: Array = field(default_factory=lambda: np.zeros(5))


def rigid_body(raw: dict) -> RigidBody:
    """A datasheet link entry {mass, com, inertia (principal, diagonal)} as a RigidBody."""
    return RigidBody(float(raw['mass']), np.array(raw['com'], dtype=float),
                     np.diag(np.array(raw['inertia'], float)))


def load_wall_arm(path: str | Path | None = None) -> WallArm:
    """Read the wall-arm datasheet; the racket plate's mass is lumped into link 6."""
    with open(DATASHEET_PATH if path is None else path, encoding='utf-8') as f:
        raw = yaml.safe_load(f)
    racket = raw['geometry']['racket']
    tool_offset = np.array(racket['offset'], dtype=float)
    tool_rotation = np.array(racket['rotation'], dtype=float)
    joints = []
    for spec in raw['joints']:
        link = rigid_body(raw['links'][spec['name']])
        if spec is raw['joints'][-1]:  # the racket is rigid on the last link
            link = link.combined(
                rigid_body(raw["links"]["racket"]).transformed(tool_rotation, tool_offset)
            )
        locked = spec.get('locked_at')
        joints.append(
            Joint(
                spec["name"],
                np.array(spec["offset"], float),
                np.array(spec["axis"], float),
                link,
                None if locked is None else float(locked),
            )
        )
    act = raw['actuators']
    chain = SerialChain(tuple(joints), tool_offset, tool_rotation)
    names = tuple(str(n) for n in act['names'])
    if names != tuple(chain.joints[i].name for i in chain.active):
        raise ValueError(f'actuator names {names} do not match the active joints of the chain')
    return WallArm(
        chain,
        float(racket["side"]),
        float(racket["thickness"]),
        float(raw["wall"]["distance"]),
        names,
        *(
            np.array(act[k], dtype=float)
            for k in ("position_min", "position_max", "torque_max", "damping")
        ),
        np.array(act.get("coulomb", [0.0] * len(names)), dtype=float),
    )


@lru_cache(maxsize=1)
def default_wall_arm() -> WallArm:
    """The package datasheet, read once."""
    return load_wall_arm()


def _arm(arm: WallArm | None) -> WallArm:
    return default_wall_arm() if arm is None else arm


def normal_angles(n: Array) -> Array:
    """(theta_Rx, theta_Ry) of a face normal n (the module docstring's definition)."""
    return np.array([math.atan2(n[1], n[2]), math.atan2(-n[0], n[2])])


def normal_from_angles(theta_rx: float, theta_ry: float) -> Array:
    """The unit face normal with the given (theta_Rx, theta_Ry), |angles| < 90 deg, n_z > 0."""
    n = np.array([-math.tan(theta_ry), math.tan(theta_rx), 1.0])
    return n / np.linalg.norm(n)


def _angle_gradient(n: Array) -> Array:
    """2x3: d(theta_Rx, theta_Ry) / dn."""
    ryz, rxz = n[1] ** 2 + n[2] ** 2, n[0] ** 2 + n[2] ** 2
    return np.array([[0.0, n[2] / ryz, -n[1] / ryz], [-n[2] / rxz, 0.0, n[0] / rxz]])


def racket_frame(q: Array, arm: WallArm | None = None) -> tuple[Array, Array]:
    """World rotation R_BR (columns x_R, y_R, n) and centre p_R of the racket."""
    return tool_frame(_arm(arm).chain, q)


def racket_pose(q: Array, arm: WallArm | None = None) -> Array:
    """x_R = [h_1(q); h_2(q)] of eq. (2): racket centre and (theta_Rx, theta_Ry)."""
    r, p = racket_frame(q, arm)
    return np.concatenate([p, normal_angles(r[:, 2])])


def racket_jacobian(q: Array, arm: WallArm | None = None) -> Array:
    """J_R of eq. (3), 5x5: xdot_R = J_R qd. Angle rows: d theta / dn . (omega x n)."""
    a = _arm(arm)
    r, p = racket_frame(q, a)
    jg = geometric_jacobian(a.chain, q, p)
    n = r[:, 2]
    n_cross = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    return np.vstack([jg[:3], _angle_gradient(n) @ (-n_cross) @ jg[3:]])


def racket_jacobian_dot_qd(
    q: Array, qd: Array, arm: WallArm | None = None, eps: float = 1e-6
) -> Array:
    """Jdot_R qd (the racket's acceleration at zero joint acceleration), by a central difference of
    J_R along qd: (J(q + eps qd) - J(q - eps qd)) / (2 eps) qd, error O(eps^2 |qd|^3)."""
    qd = np.asarray(qd, dtype=float)
    scale = max(1.0, float(np.linalg.norm(qd)))
    h = eps / scale
    dj = (racket_jacobian(q + h * qd, arm) - racket_jacobian(q - h * qd, arm)) / (2.0 * h)
    return dj @ qd


class RacketMotion(NamedTuple):
    """x_R = h(q) (eq. 2), J_R (eq. 3) and Jdot_R qd at one joint state."""

    x: Array
    jacobian: Array
    jdot_qd: Array


def _pose_and_columns(fc, frames) -> tuple[list[float], list[tuple[float, ...]]]:
    """x_R and the columns of J_R (one per active joint) from one pass's frames, plain floats."""
    p, n = frames.tool_origin, frames.tool_rotation[2]
    ryz, rxz = n[1] * n[1] + n[2] * n[2], n[0] * n[0] + n[2] * n[2]
    columns = []
    for i in fc.active:
        z = frames.axes[i]
        v = cross(z, sub(p, frames.origins[i]))
        m = cross(z, n)                              # the normal's rate per unit qd_i
        columns.append((v[0], v[1], v[2], (n[2] * m[1] - n[1] * m[2]) / ryz,
                        (n[0] * m[2] - n[2] * m[0]) / rxz))
    return [p[0], p[1], p[2], math.atan2(n[1], n[2]), math.atan2(-n[0], n[2])], columns


def _jdot_qd(fc, frames, qd: Array) -> list[float]:
    """Jdot_R qd, exact: the racket's acceleration at zero joint acceleration (see
    :func:`racket_motion`)."""
    p, n = frames.tool_origin, frames.tool_rotation[2]
    ryz, rxz = n[1] * n[1] + n[2] * n[2], n[0] * n[0] + n[2] * n[2]
    omegas, alphas, accs = fc.motion(frames, fc.full(qd), [0.0] * fc.n)
    w, alpha, r = omegas[-1], alphas[-1], sub(p, frames.origins[-1])
    a = add3(accs[-1], cross(alpha, r), cross(w, cross(w, r)))
    nd = cross(w, n)
    ndd = add(cross(alpha, n), cross(w, nd))
    thx_d = (n[2] * nd[1] - n[1] * nd[2]) / ryz
    thy_d = (n[0] * nd[2] - n[2] * nd[0]) / rxz
    thx_dd = ((n[2] * ndd[1] - n[1] * ndd[2]) - 2.0 * thx_d * (n[1] * nd[1] + n[2] * nd[2])) / ryz
    thy_dd = ((n[0] * ndd[2] - n[2] * ndd[0]) - 2.0 * thy_d * (n[0] * nd[0] + n[2] * nd[2])) / rxz
    return [a[0], a[1], a[2], thx_dd, thy_dd]


def racket_motion(q: Array, qd: Array, arm: WallArm | None = None) -> RacketMotion:
    """``racket_pose``, ``racket_jacobian`` and ``racket_jacobian_dot_qd`` from one
    forward-kinematics pass in plain floats (``float_chain``), for the torque loop: the same
    equations, a few times cheaper than the numpy functions (a test pins them together).

    Jdot_R qd is exact here (the racket's acceleration at zero joint acceleration, by the
    Newton-Euler forward recursion), where ``racket_jacobian_dot_qd`` differences J_R. For the
    angle rows, with ndot = omega x n and nddot = alpha x n + omega x ndot:
    theta_Rx = atan2(n_y, n_z) has thdot = (n_z ndot_y - n_y ndot_z) / r_yz and
    thddot = (n_z nddot_y - n_y nddot_z) / r_yz - 2 thdot (n_y ndot_y + n_z ndot_z) / r_yz,
    r_yz = n_y^2 + n_z^2; theta_Ry = atan2(-n_x, n_z) likewise with (-n_x, n_z).
    """
    fc = float_chain(_arm(arm).chain)
    frames = fc.frames(q)
    x, columns = _pose_and_columns(fc, frames)
    return RacketMotion(np.array(x), np.array(columns).T, np.array(_jdot_qd(fc, frames, qd)))


def racket_pose_jacobian(q: Array, arm: WallArm | None = None) -> tuple[Array, Array]:
    """``racket_pose`` and ``racket_jacobian`` from one plain-float pass (``racket_motion``'s)."""
    fc = float_chain(_arm(arm).chain)
    x, columns = _pose_and_columns(fc, fc.frames(q))
    return np.array(x), np.array(columns).T


def racket_jacobian_dot_qd_exact(q: Array, qd: Array, arm: WallArm | None = None) -> Array:
    """Jdot_R qd exactly (``racket_motion``'s), in plain floats."""
    fc = float_chain(_arm(arm).chain)
    return np.array(_jdot_qd(fc, fc.frames(q), qd))


def racket_motion_numpy(q: Array, qd: Array, arm: WallArm | None = None) -> RacketMotion:
    """:class:`RacketMotion` from the numpy functions (Jdot_R qd by differences): the reference
    ``racket_motion`` is checked and timed against."""
    return RacketMotion(racket_pose(q, arm), racket_jacobian(q, arm),
                        racket_jacobian_dot_qd(q, qd, arm))


def pose_error(x_target: Array, x: Array) -> Array:
    """x_target - x with the two angles wrapped into (-pi, pi]."""
    e = np.asarray(x_target, dtype=float) - np.asarray(x, dtype=float)
    e[3:] = np.remainder(e[3:] + math.pi, 2.0 * math.pi) - math.pi
    return e


def inverse_kinematics(x_target: Array, q_seed: Array | None = None, arm: WallArm | None = None,
                       tol: float = 1e-12, max_iter: int = 100, damping: float = 1e-4,
                       float_path: bool = True) -> Array:
    """q with racket_pose(q) = x_target, by damped Newton (Levenberg-Marquardt) from q_seed.

    Step dq = (J^T J + lambda^2 I)^-1 J^T e, lambda = damping; each step is limited to 0.3 rad so a
    far seed does not jump to another branch. The damping only matters near singularities; at
    convergence the error is below tol (metres / radians, max norm). Raises ValueError otherwise.
    The pose and J_R of each iterate come from one plain-float pass (:func:`solve_ik`);
    ``float_path=False`` takes the numpy ``racket_pose`` / ``racket_jacobian`` (the reference a
    test pins the float path to).
    """
    if float_path:
        return solve_ik(x_target, q_seed, arm, tol, max_iter, damping)[0]
    a = _arm(arm)
    q = np.array(NOMINAL_SEED if q_seed is None else q_seed, dtype=float)
    for _ in range(max_iter):
        e = pose_error(x_target, racket_pose(q, a))
        if float(np.max(np.abs(e))) < tol:
            return q
        j = racket_jacobian(q, a)
        dq = np.linalg.solve(j.T @ j + damping**2 * np.eye(len(q)), j.T @ e)
        step = float(np.max(np.abs(dq)))
        q = q + (dq * (0.3 / step) if step > 0.3 else dq)
    raise ValueError(f'IK did not converge to {x_target} (error {e}) from seed {q_seed}')


def solve_ik(x_target: Array, q_seed: Array | None = None, arm: WallArm | None = None,
             tol: float = 1e-12, max_iter: int = 100, damping: float = 1e-4
             ) -> tuple[Array, Array]:
    """:func:`inverse_kinematics` with each iterate's pose and J_R from one plain-float pass
    (numpy's per-call overhead on the chain's 3-vectors was most of the wall law's CPU, issue
    11); returns q and J_R at q (the pass that found it converged), which eq. (3)'s rates need.
    """
    a = _arm(arm)
    fc = float_chain(a.chain)
    target = [float(v) for v in x_target]
    q = np.array(NOMINAL_SEED if q_seed is None else q_seed, dtype=float)
    reg = damping**2 * np.eye(len(q))
    for _ in range(max_iter):
        x, columns = _pose_and_columns(fc, fc.frames(q))
        e = [t - v for t, v in zip(target, x)]
        # the angles wrapped into (-pi, pi], as pose_error (Python's % is numpy's remainder)
        e[3] = (e[3] + math.pi) % (2.0 * math.pi) - math.pi
        e[4] = (e[4] + math.pi) % (2.0 * math.pi) - math.pi
        j = np.array(columns).T
        if max(abs(v) for v in e) < tol:
            return q, j
        dq = np.linalg.solve(j.T @ j + reg, j.T @ np.array(e))
        step = float(np.max(np.abs(dq)))
        q = q + (dq * (0.3 / step) if step > 0.3 else dq)
    raise ValueError(f'IK did not converge to {x_target} (error {np.array(e)}) from seed {q_seed}')


__all__ = [
    'NOMINAL_SEED',
    'RacketMotion',
    'WallArm',
    'default_wall_arm',
    'inverse_kinematics',
    'load_wall_arm',
    'normal_angles',
    'normal_from_angles',
    'pose_error',
    'racket_frame',
    'racket_jacobian',
    'racket_jacobian_dot_qd',
    'racket_jacobian_dot_qd_exact',
    'racket_motion',
    'racket_motion_numpy',
    'racket_pose',
    'racket_pose_jacobian',
    'rigid_body',
    'solve_ik',
]
