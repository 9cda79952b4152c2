"""Rigid-body dynamics of the 3-link Buehgler arm from its datasheet (section 2.4). No ROS imports.

    tau = M(q) qdd + C(q, qd) qd + g(q) + D qd

The arm is the serial chain Rz(q1) . Trans(0, d2, 0) Ry(q2) . Rz(q3)
(juggler_description.buehgler_kinematics.buehgler_chain), so everything comes from the one
serial-chain model (SerialChainDynamics: M(q), bias, energies, forward dynamics) except the
recursive Newton-Euler pass itself, which is written here for these three frames in plain
floats: it runs on the torque loop's critical path (sim -> torque controller -> sim) every tick,
and the generic numpy pass costs several times as much (docs/results.md, "dynamics fast path").
A test checks the two agree.
"""

from __future__ import annotations

import math

import numpy as np

from juggler_control.impact_model import GRAVITY
from juggler_control.serial_chain_dynamics import SerialChainDynamics
from juggler_description.buehgler_kinematics import ArmDatasheet, buehgler_chain, default_datasheet
from juggler_description.float_chain import Frame as _Frame
from juggler_description.float_chain import Vec as _Vec
from juggler_description.float_chain import add as _add
from juggler_description.float_chain import add3 as _add3
from juggler_description.float_chain import cross as _cross
from juggler_description.float_chain import dot as _dot
from juggler_description.float_chain import rotate as _rotate
from juggler_description.float_chain import scale as _scale
from juggler_description.float_chain import sub as _sub

Array = np.ndarray


def _inertia_times(frame: _Frame, principal: _Vec, v: _Vec) -> _Vec:
    """(R diag(principal) R^T) v, without forming the world-frame inertia."""
    x, y, z = frame
    return _rotate(frame, (_dot(x, v) * principal[0], _dot(y, v) * principal[1],
                           _dot(z, v) * principal[2]))


class ArmDynamics(SerialChainDynamics):
    """The Buehgler's Lagrangian model: the serial chain's, with the RNEA pass in plain floats."""

    def __init__(self, datasheet: ArmDatasheet | None = None, gravity: float = GRAVITY) -> None:
        ds = default_datasheet() if datasheet is None else datasheet
        super().__init__(buehgler_chain(ds), np.array(ds.joints.damping), gravity)
        self.d2 = ds.geometry.d2
        # (mass, com in link frame, principal inertia) as floats for the scalar RNEA
        self._links = tuple((float(link.mass), tuple(float(v) for v in link.com),
                             tuple(float(v) for v in link.inertia)) for link in ds.links)

    def rnea(self, q: Array, qd: Array, qdd: Array, gravity: bool = True) -> Array:
        """tau = M qdd + C qd (+ g if ``gravity``), without friction, by recursive Newton-Euler.

        Gravity enters as an upward acceleration of the base (the usual trick), so it needs no
        separate term. Forward pass: link velocities and accelerations; backward pass: the force and
        moment each link's joint transmits; tau_i = axis_i . moment_i.

        Plain floats and tuples, not numpy: every quantity is a 3-vector, and numpy's per-call
        overhead on tiny arrays dominates the arithmetic (the measured ratio is in
        docs/results.md).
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
        """The three link frames in floats: (x, y, z) axis triples, origins, joint axes."""
        c1, s1 = math.cos(q1), math.sin(q1)
        c2, s2 = math.cos(q2), math.sin(q2)
        c3, s3 = math.cos(q3), math.sin(q3)
        f1 = ((c1, s1, 0.0), (-s1, c1, 0.0), (0.0, 0.0, 1.0))              # Rz(q1)
        x2, y2, z2 = (c1 * c2, s1 * c2, -s2), f1[1], (c1 * s2, s1 * s2, c2)    # Rz(q1) Ry(q2)
        f3 = (_add(_scale(x2, c3), _scale(y2, s3)), _sub(_scale(y2, c3), _scale(x2, s3)), z2)
        o = (-s1 * self.d2, c1 * self.d2, 0.0)
        return (f1, (x2, y2, z2), f3), ((0.0, 0.0, 0.0), o, o), (f1[2], y2, z2)


__all__ = ['ArmDynamics']
