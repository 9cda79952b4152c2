"""Coulomb (dry) joint friction, smoothed: Fc tanh(v / v_s). No ROS imports.

The friction model of identification (``dynamic_regressor``: Fc sign(qd)) with the sign smoothed
through zero over a small velocity ``v_s``. Two users, one definition:

- the controllers (``computed_torque``, ``task_space_control``) add it as a feedforward at the
  *reference* joint velocity, ``tau += Fc tanh(qd_ref / v_s)``;
- the numpy plant (``arm_plant``) applies it at the *actual* velocity.

Why the reference velocity in the controllers: compensation at the measured qd is a feedback of
slope Fc / v_s at rest, a negative damping. For the Buehgler's joint 3 (Fc ~ 0.3 N m identified on
the perturbed rig, v_s = 0.05 rad/s) that is 6 N m s/rad, against the loop's own damping
Kd m_33 = 80 /s * ~0.006 kg m^2 ~ 0.5 N m s/rad: the arm would limit-cycle about every rest and
every velocity reversal, and a real encoder's velocity noise would chatter through the sign. The
reference is smooth, noise-free and known a period ahead; while tracking, qd ~ qd_ref, so the
feedforward has the friction's sign everywhere except within the few milliseconds of a reversal,
where dry friction is indeterminate anyway (anything in [-Fc, Fc]) and the PD takes the rest. A
reference at rest gets no friction torque at all: the PD holds against the stiction.

Why tanh with v_s = 0.05 rad/s: a reference through zero at the juggle's 15-50 rad/s^2 crosses
+-v_s in 2-7 ms, one to three control periods, so the feedforward turns over about as fast as the
loop can follow instead of as a 2 Fc step in one period; above 3 v_s = 0.15 rad/s it is within
0.5 % of Fc sign(qd), and identification leaves out rows slower than 0.2 rad/s, so the term is
compensated where it was measured.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray

#: rad/s: the velocity over which Fc tanh(v / v_s) turns through zero.
DEFAULT_COULOMB_SMOOTHING = 0.05


def coulomb_torque(coulomb: Array, velocity: Array,
                   smoothing: float = DEFAULT_COULOMB_SMOOTHING) -> Array:
    """Fc tanh(v / v_s) per joint (N m): the torque dry friction takes at joint velocity v."""
    if not smoothing > 0.0:
        raise ValueError(f'coulomb smoothing must be a positive velocity (rad/s), got {smoothing}')
    return np.asarray(coulomb, dtype=float) * np.tanh(np.asarray(velocity, dtype=float) / smoothing)


__all__ = ['DEFAULT_COULOMB_SMOOTHING', 'coulomb_torque']
