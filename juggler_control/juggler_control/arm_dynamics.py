"""Rigid-body dynamics of the 3-link Buehgler arm from its datasheet (section 2.4). No ROS imports.

    tau = M(q) qdd + C(q, qd) qd + g(q) + D qd

computed by recursive Newton-Euler (RNEA) in world coordinates. Link frames (datasheet):
link1 = Rz(q1); link2 = Rz(q1) Trans(0, d2, 0) Ry(q2); link3 = H(q) = link2 Rz(q3). Each link's mass,
centre of mass and principal inertia (about the com, diagonal in the link frame) come from the YAML;
D = diag(damping) is the datasheet's viscous joint friction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from juggler_description.buehgler_kinematics import ArmDatasheet, cross3, default_datasheet

from juggler_control.impact_model import GRAVITY

Array = np.ndarray
_Vec = tuple[float, float, float]
#: A rotation as its three columns (the frame's x, y, z axes in world coordinates).
_Frame = tuple[_Vec, _Vec, _Vec]


# Scalar 3-vector algebra for the RNEA (see ArmDynamics.rnea for why not numpy).
def _add(a: _Vec, b: _Vec) -> _Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _add3(a: _Vec, b: _Vec, c: _Vec) -> _Vec:
    return (a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2])


def _sub(a: _Vec, b: _Vec) -> _Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _scale(a: _Vec, k: float) -> _Vec:
    return (a[0] * k, a[1] * k, a[2] * k)


def _dot(a: _Vec, b: _Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: _Vec, b: _Vec) -> _Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _rotate(frame: _Frame, v: _Vec) -> _Vec:
    """R v for R given by its columns."""
    x, y, z = frame
    return (x[0] * v[0] + y[0] * v[1] + z[0] * v[2],
            x[1] * v[0] + y[1] * v[1] + z[1] * v[2],
            x[2] * v[0] + y[2] * v[1] + z[2] * v[2])


def _inertia_times(frame: _Frame, principal: _Vec, v: _Vec) -> _Vec:
    """(R diag(principal) R^T) v, without forming the world-frame inertia."""
    x, y, z = frame
    return _rotate(frame, (_dot(x, v) * principal[0], _dot(y, v) * principal[1],
                           _dot(z, v) * principal[2]))


def _rz(a: float) -> Array:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(a: float) -> Array:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class LinkKinematics:
    """World-frame pose of the three link frames: rotations (3, 3, 3), origins (3, 3), joint axes (3, 3)."""

    rotations: Array
    origins: Array
    axes: Array


class ArmDynamics:
    """Lagrangian model of the arm: inverse dynamics by RNEA, M(q), bias terms, energies."""

    def __init__(self, datasheet: ArmDatasheet | None = None, gravity: float = GRAVITY) -> None:
        ds = default_datasheet() if datasheet is None else datasheet
        self.d2 = ds.geometry.d2
        self.gravity = gravity
        self.masses = np.array([link.mass for link in ds.links])
        self.coms = np.array([link.com for link in ds.links])          # in link frames
        self.inertias = np.array([np.diag(link.inertia) for link in ds.links])
        self.damping = np.array(ds.joints.damping)
        # The same numbers as floats for the scalar RNEA: (mass, com in link frame, principal inertia).
        self._links = tuple((float(link.mass), tuple(float(v) for v in link.com),
                             tuple(float(v) for v in link.inertia)) for link in ds.links)

    # --- kinematics of the link frames ---------------------------------------------------------
    def link_kinematics(self, q: Array) -> LinkKinematics:
        r1 = _rz(q[0])
        r2 = r1 @ _ry(q[1])
        r3 = r2 @ _rz(q[2])
        o = r1 @ np.array([0.0, self.d2, 0.0])
        # Joint i turns link i about: z of link1, y of link2, z of link3 (all through the link origins).
        axes = np.array([r1[:, 2], r2[:, 1], r3[:, 2]])
        return LinkKinematics(rotations=np.array([r1, r2, r3]), origins=np.array([np.zeros(3), o, o]), axes=axes)

    # --- recursive Newton-Euler ------------------------------------------------------------------
    def rnea(self, q: Array, qd: Array, qdd: Array, gravity: bool = True) -> Array:
        """tau = M qdd + C qd (+ g if ``gravity``), without friction, by recursive Newton-Euler.

        Gravity enters as an upward acceleration of the base (the usual trick), so it needs no
        separate term. Forward pass: link velocities and accelerations; backward pass: the force and
        moment each link's joint transmits; tau_i = axis_i . moment_i.

        Plain floats and tuples, not numpy: every quantity is a 3-vector, and numpy's ~1 us per
        operation on tiny arrays made this ~110 us CPU per call; as scalar Python it is ~15 us, and
        it sits on the torque loop's critical path (sim -> torque controller -> sim) every tick.
        """
        frames, origins, axes = self._frames(float(q[0]), float(q[1]), float(q[2]))
        omega = omega_dot = prev_origin = (0.0, 0.0, 0.0)
        acc_origin = (0.0, 0.0, self.gravity if gravity else 0.0)
        forces, moments, com_offsets = [], [], []
        for i in range(3):
            mass, com, inertia = self._links[i]
            # Origin i is fixed in link i-1: carry its acceleration with link i-1's motion.
            d = _sub(origins[i], prev_origin)
            acc_origin = _add3(acc_origin, _cross(omega_dot, d), _cross(omega, _cross(omega, d)))
            z = axes[i]
            zqd = _scale(z, float(qd[i]))
            omega_dot = _add3(omega_dot, _scale(z, float(qdd[i])), _cross(omega, zqd))
            omega = _add(omega, zqd)
            frame = frames[i]
            c = _rotate(frame, com)                                    # com offset from origin i
            acc_com = _add3(acc_origin, _cross(omega_dot, c), _cross(omega, _cross(omega, c)))
            forces.append(_scale(acc_com, mass))
            moments.append(_add(_inertia_times(frame, inertia, omega_dot),
                                _cross(omega, _inertia_times(frame, inertia, omega))))
            com_offsets.append(c)
            prev_origin = origins[i]
        tau = np.zeros(3)
        f_next = n_next = (0.0, 0.0, 0.0)
        for i in (2, 1, 0):
            n_i = _add3(moments[i], _cross(com_offsets[i], forces[i]), n_next)
            if i < 2:
                n_i = _add(n_i, _cross(_sub(origins[i + 1], origins[i]), f_next))
            f_next = _add(forces[i], f_next)
            n_next = n_i
            tau[i] = _dot(axes[i], n_i)
        return tau

    def _frames(self, q1: float, q2: float, q3: float) -> tuple[tuple[_Frame, _Frame, _Frame],
                                                                 tuple[_Vec, _Vec, _Vec],
                                                                 tuple[_Vec, _Vec, _Vec]]:
        """:meth:`link_kinematics` in floats: link frames as (x, y, z) axis triples, origins, axes."""
        c1, s1 = math.cos(q1), math.sin(q1)
        c2, s2 = math.cos(q2), math.sin(q2)
        c3, s3 = math.cos(q3), math.sin(q3)
        f1 = ((c1, s1, 0.0), (-s1, c1, 0.0), (0.0, 0.0, 1.0))              # Rz(q1)
        x2, y2, z2 = (c1 * c2, s1 * c2, -s2), f1[1], (c1 * s2, s1 * s2, c2)    # Rz(q1) Ry(q2)
        f3 = (_add(_scale(x2, c3), _scale(y2, s3)), _sub(_scale(y2, c3), _scale(x2, s3)), z2)
        o = (-s1 * self.d2, c1 * self.d2, 0.0)
        return (f1, (x2, y2, z2), f3), ((0.0, 0.0, 0.0), o, o), (f1[2], y2, z2)

    def inverse_dynamics(self, q: Array, qd: Array, qdd: Array) -> Array:
        """tau = M(q) qdd + C(q, qd) qd + g(q) + D qd (the joint torques that produce qdd)."""
        return self.rnea(q, qd, qdd) + self.damping * np.asarray(qd, dtype=float)

    def com_jacobians(self, q: Array) -> tuple[Array, Array]:
        """Per-link com velocity and angular velocity Jacobians (3, 3, 3): v_i = Jv[i] qd, w_i = Jw[i] qd."""
        kin = self.link_kinematics(q)
        jv = np.zeros((3, 3, 3))
        jw = np.zeros((3, 3, 3))
        for i in range(3):
            c = kin.origins[i] + kin.rotations[i] @ self.coms[i]
            for j in range(i + 1):
                jv[i, :, j] = cross3(kin.axes[j], c - kin.origins[j])
                jw[i, :, j] = kin.axes[j]
        return jv, jw

    def mass_matrix(self, q: Array) -> Array:
        """M(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i (the kinetic energy's Hessian in qd).

        Same as the RNEA columns M e_j (checked in the tests) at a third of the cost.
        """
        kin = self.link_kinematics(q)
        jv, jw = self.com_jacobians(q)
        m = np.zeros((3, 3))
        for i in range(3):
            inertia = kin.rotations[i] @ self.inertias[i] @ kin.rotations[i].T
            m += self.masses[i] * jv[i].T @ jv[i] + jw[i].T @ inertia @ jw[i]
        return m

    def mass_matrix_rnea(self, q: Array) -> Array:
        """M(q) by RNEA: column j is tau with qdd = e_j, qd = 0 and no gravity."""
        zero = np.zeros(3)
        return np.column_stack([self.rnea(q, zero, e, gravity=False) for e in np.eye(3)])

    def coriolis(self, q: Array, qd: Array) -> Array:
        """C(q, qd) qd: centrifugal and Coriolis torques."""
        return self.rnea(q, qd, np.zeros(3), gravity=False)

    def gravity_torque(self, q: Array) -> Array:
        """g(q) = dV/dq."""
        zero = np.zeros(3)
        return self.rnea(q, zero, zero)

    def bias(self, q: Array, qd: Array) -> Array:
        """C(q, qd) qd + g(q) + D qd: everything in tau that does not multiply qdd."""
        return self.rnea(q, qd, np.zeros(3)) + self.damping * np.asarray(qd, dtype=float)

    def forward_dynamics(self, q: Array, qd: Array, tau: Array) -> Array:
        """qdd = M(q)^{-1} (tau - C qd - g - D qd)."""
        return np.linalg.solve(self.mass_matrix(q), np.asarray(tau, dtype=float) - self.bias(q, qd))

    def step_rk4(self, q: Array, qd: Array, tau: Array, dt: float) -> tuple[Array, Array]:
        """One classical Runge-Kutta step of the arm under constant torque (a pure-numpy arm simulator)."""
        def f(x: Array) -> Array:
            return np.concatenate([x[3:], self.forward_dynamics(x[:3], x[3:], tau)])

        x = np.concatenate([np.asarray(q, dtype=float), np.asarray(qd, dtype=float)])
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x[:3], x[3:]

    # --- energies (independent of the RNEA, for checks) -----------------------------------------
    def kinetic_energy(self, q: Array, qd: Array) -> float:
        """Sum over links of 1/2 m v_com^2 + 1/2 omega^T I omega (from the link kinematics, not from M)."""
        kin = self.link_kinematics(q)
        jv, jw = self.com_jacobians(q)
        energy = 0.0
        for i in range(3):
            v, omega = jv[i] @ qd, jw[i] @ qd
            inertia = kin.rotations[i] @ self.inertias[i] @ kin.rotations[i].T
            energy += 0.5 * self.masses[i] * float(v @ v) + 0.5 * float(omega @ inertia @ omega)
        return energy

    def potential_energy(self, q: Array) -> float:
        """Sum of m g z_com (zero at the base)."""
        kin = self.link_kinematics(q)
        return sum(self.masses[i] * self.gravity * float((kin.origins[i] + kin.rotations[i] @ self.coms[i])[2])
                   for i in range(3))


__all__ = ['ArmDynamics', 'LinkKinematics']
