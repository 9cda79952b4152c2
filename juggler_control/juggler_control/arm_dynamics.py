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

from juggler_control.buehgler_kinematics import ArmDatasheet, cross3, default_datasheet
from juggler_control.impact_model import GRAVITY

Array = np.ndarray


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
        """
        q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
        kin = self.link_kinematics(q)
        omega = np.zeros(3)
        omega_dot = np.zeros(3)
        acc_origin = np.array([0.0, 0.0, self.gravity if gravity else 0.0])
        prev_origin = np.zeros(3)
        forces, moments, com_offsets = [], [], []
        for i in range(3):
            # Origin i is fixed in link i-1: carry its acceleration with link i-1's motion.
            d = kin.origins[i] - prev_origin
            acc_origin = acc_origin + cross3(omega_dot, d) + cross3(omega, cross3(omega, d))
            z = kin.axes[i]
            omega_dot = omega_dot + z * qdd[i] + cross3(omega, z * qd[i])
            omega = omega + z * qd[i]
            r = kin.rotations[i]
            c = r @ self.coms[i]                                           # com offset from origin i
            acc_com = acc_origin + cross3(omega_dot, c) + cross3(omega, cross3(omega, c))
            inertia = r @ self.inertias[i] @ r.T
            forces.append(self.masses[i] * acc_com)
            moments.append(inertia @ omega_dot + cross3(omega, inertia @ omega))
            com_offsets.append(c)
            prev_origin = kin.origins[i]
        tau = np.zeros(3)
        f_next = np.zeros(3)
        n_next = np.zeros(3)
        for i in (2, 1, 0):
            lever_next = (kin.origins[i + 1] - kin.origins[i]) if i < 2 else np.zeros(3)
            n_i = moments[i] + cross3(com_offsets[i], forces[i]) + n_next + cross3(lever_next, f_next)
            f_next = forces[i] + f_next
            n_next = n_i
            tau[i] = kin.axes[i] @ n_i
        return tau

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
