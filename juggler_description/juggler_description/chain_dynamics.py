"""Rigid-body dynamics of any serial chain of revolute joints (eq. 1 of Nakashima et al.). No ROS.

The project's one rigid-body model: the controller's inverse dynamics
(``juggler_control.serial_chain_dynamics``, gravity from the shared ballistics) and the numpy
hardware driver's forward dynamics (``juggler_sim.rigid_body_world``) are this class. Gravity is
a constructor argument: this package imports nothing of ours, and the value is defined once in
``juggler_interfaces.ballistics``.

    tau = M(q) qdd + C(q, qd) qd + N(q) (+ D qd)

by recursive Newton-Euler in world coordinates, for a
:class:`~juggler_description.serial_chain.SerialChain` (locked joints are rigid: zero rate, and
their torque is the brake's, not returned). The Buehgler arm is the chain Rz(q1) . Trans(0, d2, 0)
Ry(q2) . Rz(q3): ``arm_dynamics.ArmDynamics`` is this model with its RNEA pass written out in floats
(a test checks the two agree on the Buehgler datasheet).
"""

from __future__ import annotations

import numpy as np

from juggler_description.buehgler_kinematics import cross3
from juggler_description.serial_chain import SerialChain, joint_frames

Array = np.ndarray


class ChainDynamics:
    """Inverse dynamics by RNEA, M(q) from the com Jacobians, bias terms and energies of a chain."""

    def __init__(self, chain: SerialChain, damping: Array | None, gravity: float) -> None:
        self.chain = chain
        self.gravity = gravity
        self.damping = np.zeros(chain.dof) if damping is None else np.asarray(damping, dtype=float)
        self._active = list(chain.active)
        self._world_of: tuple[bytes, tuple] | None = None   # the last q's frames

    def _world(
        self, q: Array
    ) -> tuple[list[Array], list[Array], list[Array], list[Array], list[Array]]:
        """Per joint (all, locked included): rotation, origin, world axis, com, inertia about the
        com. The last q's are kept: forward dynamics asks for them three times (M, its com
        Jacobians, the bias by RNEA), a third of its cost each."""
        key = np.asarray(q, dtype=float).tobytes()
        if self._world_of is not None and self._world_of[0] == key:
            return self._world_of[1]
        rot, org, axes, coms, inertias = [], [], [], [], []
        for joint, (r, o) in zip(self.chain.joints, joint_frames(self.chain, q)):
            rot.append(r)
            org.append(o)
            axes.append(r @ joint.axis)
            coms.append(o + r @ joint.link.com)
            inertias.append(r @ joint.link.inertia @ r.T)
        self._world_of = (key, (rot, org, axes, coms, inertias))
        return self._world_of[1]

    def rnea(self, q: Array, qd: Array, qdd: Array, gravity: bool = True) -> Array:
        """tau (active joints) = M qdd + C qd (+ N if ``gravity``), no friction, by Newton-Euler.

        Gravity is an upward acceleration of the base. Forward pass: each joint origin is fixed in
        the previous link, so it is carried by that link's motion; then the joint adds z qd to omega
        and z qdd + omega x z qd to its derivative. Backward pass: the force and moment (about the
        joint origin) the joint transmits to everything outboard; tau_i = z_i . moment_i.
        """
        _, org, axes, coms, inertias = self._world(q)
        rates, accs = self.chain.full_rates(qd), self.chain.full_rates(qdd)
        omega, omega_dot = np.zeros(3), np.zeros(3)
        acc = np.array([0.0, 0.0, self.gravity if gravity else 0.0])
        prev = np.zeros(3)
        forces, moments = [], []
        for i, joint in enumerate(self.chain.joints):
            d = org[i] - prev
            acc = acc + cross3(omega_dot, d) + cross3(omega, cross3(omega, d))
            z = axes[i]
            omega_dot = omega_dot + z * accs[i] + cross3(omega, z * rates[i])
            omega = omega + z * rates[i]
            c = coms[i] - org[i]
            acc_com = acc + cross3(omega_dot, c) + cross3(omega, cross3(omega, c))
            f = joint.link.mass * acc_com
            forces.append(f)
            moments.append(
                inertias[i] @ omega_dot + cross3(omega, inertias[i] @ omega) + cross3(c, f)
            )
            prev = org[i]
        tau = np.zeros(len(self.chain.joints))
        f_out, n_out, o_out = np.zeros(3), np.zeros(3), org[-1]
        for i in reversed(range(len(self.chain.joints))):
            n_out = moments[i] + n_out + cross3(o_out - org[i], f_out)
            f_out = forces[i] + f_out
            o_out = org[i]
            tau[i] = axes[i] @ n_out
        return tau[self._active]

    def inverse_dynamics(self, q: Array, qd: Array, qdd: Array) -> Array:
        """tau = M qdd + C qd + N + D qd: the torques that produce qdd."""
        return self.rnea(q, qd, qdd) + self.damping * np.asarray(qd, dtype=float)

    def com_jacobians(self, q: Array) -> tuple[Array, Array]:
        """Per joint (all), com velocity and angular velocity Jacobians (n, 3, dof) in the active
        qd."""
        _, org, axes, coms, _ = self._world(q)
        n = len(self.chain.joints)
        jv, jw = np.zeros((n, 3, self.chain.dof)), np.zeros((n, 3, self.chain.dof))
        for i in range(n):
            for col, j in enumerate(self._active):
                if j <= i:
                    jv[i, :, col] = cross3(axes[j], coms[i] - org[j])
                    jw[i, :, col] = axes[j]
        return jv, jw

    def mass_matrix(self, q: Array) -> Array:
        """M(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i (same as the RNEA columns; cheaper)."""
        _, _, _, _, inertias = self._world(q)
        jv, jw = self.com_jacobians(q)
        m = np.zeros((self.chain.dof, self.chain.dof))
        for i, joint in enumerate(self.chain.joints):
            m += joint.link.mass * jv[i].T @ jv[i] + jw[i].T @ inertias[i] @ jw[i]
        return m

    def coriolis(self, q: Array, qd: Array) -> Array:
        """C(q, qd) qd."""
        return self.rnea(q, qd, np.zeros(self.chain.dof), gravity=False)

    def gravity_torque(self, q: Array) -> Array:
        """N(q) = dV/dq."""
        zero = np.zeros(self.chain.dof)
        return self.rnea(q, zero, zero)

    def bias(self, q: Array, qd: Array) -> Array:
        """C qd + N + D qd: everything in tau that does not multiply qdd."""
        return self.rnea(q, qd, np.zeros(self.chain.dof)) + self.damping * np.asarray(
            qd, dtype=float
        )

    def forward_dynamics(self, q: Array, qd: Array, tau: Array) -> Array:
        """qdd = M^-1 (tau - C qd - N - D qd)."""
        return np.linalg.solve(self.mass_matrix(q), np.asarray(tau, dtype=float) - self.bias(q, qd))

    def step_rk4(self, q: Array, qd: Array, tau: Array, dt: float) -> tuple[Array, Array]:
        """One classical Runge-Kutta step under constant torque (a pure-numpy arm simulator)."""
        n = self.chain.dof

        def f(x: Array) -> Array:
            return np.concatenate([x[n:], self.forward_dynamics(x[:n], x[n:], tau)])

        x = np.concatenate([np.asarray(q, dtype=float), np.asarray(qd, dtype=float)])
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x[:n], x[n:]

    def kinetic_energy(self, q: Array, qd: Array) -> float:
        """Sum of 1/2 m v_com^2 + 1/2 omega^T I omega (for checks: independent of M)."""
        _, _, _, _, inertias = self._world(q)
        jv, jw = self.com_jacobians(q)
        energy = 0.0
        for i, joint in enumerate(self.chain.joints):
            v, w = jv[i] @ qd, jw[i] @ qd
            energy += 0.5 * joint.link.mass * float(v @ v) + 0.5 * float(w @ inertias[i] @ w)
        return energy

    def potential_energy(self, q: Array) -> float:
        """Sum of m g z_com."""
        _, _, _, coms, _ = self._world(q)
        return sum(
            j.link.mass * self.gravity * float(c[2]) for j, c in zip(self.chain.joints, coms)
        )


__all__ = ['ChainDynamics']
