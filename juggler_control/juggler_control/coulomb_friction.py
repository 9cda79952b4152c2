"""Coulomb (dry) joint friction, smoothed: Fc tanh(v / v_s). No ROS imports.

The friction model of identification (``dynamic_regressor``: Fc sign(qd)) with the sign smoothed
through zero over a small velocity ``v_s``. Two users, one definition:

- the controllers (``computed_torque``, ``task_space_control``) add it as a feedforward at the
  *reference* joint velocity and the position error, ``tau += Fc tanh((qd_ref + lambda e) / v_s)``;
- the numpy plant (``arm_plant``) applies it at the *actual* velocity.

Why the reference velocity in the controllers: compensation at the measured qd is a feedback of
slope Fc / v_s at rest, a negative damping. For the Buehgler's joint 3 (Fc ~ 0.3 N m identified on
the perturbed rig, v_s = 0.05 rad/s) that is 6 N m s/rad, against the loop's own damping
Kd m_33 = 80 /s * ~0.006 kg m^2 ~ 0.5 N m s/rad: the arm would limit-cycle about every rest and
every velocity reversal, and a real encoder's velocity noise would chatter through the sign. The
reference is smooth, noise-free and known a period ahead; while tracking, qd ~ qd_ref, so the
feedforward has the friction's sign everywhere except within the few milliseconds of a reversal,
where dry friction is indeterminate anyway (anything in [-Fc, Fc]).

Why the position error too (``coulomb_compensation``: the velocity is qd_ref + lambda (q_ref - q),
lambda = ``DEFAULT_COULOMB_ERROR_RATE``): with qd_ref alone a reference at rest gets no friction
torque, and the PD alone must break the stiction, which leaves the joint stuck wherever
Kp m_jj |e| < Fc. For a light joint that is a wide dead band: the wall arm's racket-roll joint
(m ~ 0.004 kg m^2 through the task-space Kp = 625 /s^2, so 2.5 N m/rad) with Fc = 0.3 N m stays up
to 0.3 / 2.5 = 120 mrad off, and was measured 108-128 mrad off at the racket hits of the perturbed
rig (the racket still, 5.8-6.6 deg wrong in theta_Rx: the ball leaves at up to 1 m/s sideways and is
lost; with the rig's true files as much as with the calibrated ones). The error term gives the
stuck joint the friction torque in the direction it must move; it is no negative damping (it
does not depend on qd) but a position term, Fc tanh(lambda e / v_s), saturating: of slope
Fc lambda / v_s at e = 0 (60 N m/rad for Fc = 0.3 N m: ~120 rad/s on the 0.004 kg m^2 joint,
well inside the 500 Hz loop) and full Fc once |e| > 3 v_s / lambda = 15 mrad. While the joint
moves, dry friction opposes the motion with Fc and the term with at most Fc, so with Fc no larger
than the arm's it only cancels friction and never drives the joint past the reference.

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
#: 1/s: lambda of the compensation's velocity qd_ref + lambda (q_ref - q) (module docstring).
DEFAULT_COULOMB_ERROR_RATE = 10.0


def coulomb_torque(coulomb: Array, velocity: Array,
                   smoothing: float = DEFAULT_COULOMB_SMOOTHING) -> Array:
    """Fc tanh(v / v_s) per joint (N m): the torque dry friction takes at joint velocity v."""
    if not smoothing > 0.0:
        raise ValueError(f'coulomb smoothing must be a positive velocity (rad/s), got {smoothing}')
    return np.asarray(coulomb, dtype=float) * np.tanh(np.asarray(velocity, dtype=float) / smoothing)


def coulomb_compensation(coulomb: Array, qd_ref: Array, error: Array,
                         smoothing: float = DEFAULT_COULOMB_SMOOTHING,
                         error_rate: float = DEFAULT_COULOMB_ERROR_RATE) -> Array:
    """The controllers' feedforward Fc tanh((qd_ref + lambda e) / v_s) per joint (N m), e = q_ref -
    q, lambda = ``error_rate`` (1/s; 0: the reference velocity alone)."""
    if not error_rate >= 0.0:
        raise ValueError(f'coulomb error rate must be >= 0 (1/s), got {error_rate}')
    velocity = np.asarray(qd_ref, dtype=float) + error_rate * np.asarray(error, dtype=float)
    return coulomb_torque(coulomb, velocity, smoothing)


__all__ = ['DEFAULT_COULOMB_ERROR_RATE', 'DEFAULT_COULOMB_SMOOTHING', 'coulomb_compensation',
           'coulomb_torque']
