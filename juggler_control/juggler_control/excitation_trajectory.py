"""Excitation trajectories for identification: finite Fourier series (Swevers et al. 1997). No ROS.

Each joint follows

    q_i(t) = c_i + w(t) sum_l [ a_il sin(l wf t) + b_il cos(l wf t) ]

with fundamental wf = 2 pi / period and a smooth window w (0 -> 1 over ``ramp`` seconds at the
start, 1 -> 0 at the end, quintic smoothstep) so the arm starts and ends at rest at c. Candidates
with random coefficients are scaled into the joint range (less a margin), the speed limit and the
acceleration limit; among them the one whose base regressor (nominal model) has the smallest
condition number is kept, and its nominal torques are checked against the torque limits (scaled down
if needed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from juggler_control.arm_parameter_file import ArmModel
from juggler_control.base_parameters import base_parameters
from juggler_control.dynamic_regressor import regressor

Array = np.ndarray


@dataclass(frozen=True)
class FourierExcitation:
    """centre c (dof,), coefficients a, b (dof, harmonics), period and ramp (s), duration (s)."""

    centre: Array
    a: Array
    b: Array
    period: float
    ramp: float
    duration: float

    def sample(self, t: Array) -> tuple[Array, Array, Array]:
        """q, qd, qdd at times t (N,) -> each (N, dof)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        wf = 2.0 * np.pi / self.period
        harmonics = np.arange(1, self.a.shape[1] + 1)
        ph = np.outer(t, harmonics) * wf                                       # (N, L)
        s, c = np.sin(ph), np.cos(ph)
        f = s @ self.a.T + c @ self.b.T                                        # (N, dof)
        fd = (c * harmonics * wf) @ self.a.T - (s * harmonics * wf) @ self.b.T
        fdd = -(s * (harmonics * wf) ** 2) @ self.a.T - (c * (harmonics * wf) ** 2) @ self.b.T
        w, wd, wdd = _window(t, self.ramp, self.duration)
        q = self.centre + w[:, None] * f
        qd = wd[:, None] * f + w[:, None] * fd
        qdd = wdd[:, None] * f + 2.0 * wd[:, None] * fd + w[:, None] * fdd
        return q, qd, qdd


def _smoothstep(u: Array) -> tuple[Array, Array, Array]:
    u = np.clip(u, 0.0, 1.0)
    return (
        10 * u**3 - 15 * u**4 + 6 * u**5,
        30 * u**2 - 60 * u**3 + 30 * u**4,
        60 * u - 180 * u**2 + 120 * u**3,
    )


def _window(t: Array, ramp: float, duration: float) -> tuple[Array, Array, Array]:
    """Up over [0, ramp], 1, down over [duration - ramp, duration]; value and two derivatives."""
    up, upd, updd = _smoothstep(t / ramp)
    down, downd, downdd = _smoothstep((duration - t) / ramp)
    return (up * down, upd / ramp * down - up * downd / ramp,
            updd / ramp**2 * down - 2.0 * upd * downd / ramp**2 + up * downdd / ramp**2)


def design_excitation(
    model: ArmModel,
    duration: float = 20.0,
    period: float = 10.0,
    harmonics: int = 5,
    centre: Array | None = None,
    max_speed: float = 2.5,
    max_acceleration: float = 15.0,
    margin: float = 0.15,
    torque_fraction: float = 0.7,
    candidates: int = 12,
    seed: int = 0,
    rate: float = 50.0,
) -> tuple[FourierExcitation, float]:
    """The best of ``candidates`` random Fourier excitations within the limits, and its condition
    number.

    Limits: positions within [min + margin, max - margin] (rad; a joint with a range wider than 2 pi
    is kept within +-pi of ``centre``), |qd| <= max_speed (rad/s), |qdd| <= max_acceleration
    (rad/s^2), nominal torques within torque_fraction of the motor limits.
    """
    from juggler_control.arm_identification import condition_number  # circular at import time

    rng = np.random.default_rng(seed)
    lo = np.maximum(model.position_min + margin, -np.pi + 0.2)
    hi = np.minimum(model.position_max - margin, np.pi - 0.2)
    c = 0.5 * (lo + hi) if centre is None else np.asarray(centre, dtype=float)
    amplitude = np.minimum(c - lo, hi - c)
    if np.any(amplitude <= 0.0):
        raise ValueError(f'centre {c} is not inside the joint range less the margin [{lo}, {hi}]')
    base = base_parameters(model.chain)
    t = np.arange(0.0, duration, 1.0 / rate)
    best: tuple[float, FourierExcitation] | None = None
    for _ in range(candidates):
        a = rng.normal(size=(model.dof, harmonics)) / np.arange(1, harmonics + 1)
        b = rng.normal(size=(model.dof, harmonics)) / np.arange(1, harmonics + 1)
        exc = FourierExcitation(c, a, b, period, min(2.0, duration / 5.0), duration)
        exc = _scaled(exc, t, amplitude, max_speed, max_acceleration)
        q, qd, qdd = exc.sample(t)
        y = base.reduce(regressor(model.chain, q, qd, qdd)).reshape(-1, base.count)
        cond = condition_number(y)
        if best is None or cond < best[0]:
            best = (cond, exc)
    assert best is not None
    cond, exc = best
    q, qd, qdd = exc.sample(t)
    tau = (regressor(model.chain, q, qd, qdd) @ model.theta())
    ratio = float(np.max(np.abs(tau) / (torque_fraction * model.torque_max)))
    if (
        ratio > 1.0
    ):  # slow down: torques are mostly inertial and friction; time scaling by 1/sqrt(ratio)
        factor = 1.0 / np.sqrt(ratio)
        exc = FourierExcitation(exc.centre, exc.a, exc.b, exc.period / factor, exc.ramp / factor,
                                exc.duration / factor)
    return exc, cond


def _scaled(exc: FourierExcitation, t: Array, amplitude: Array, max_speed: float,
            max_acceleration: float) -> FourierExcitation:
    """Per joint the largest scale of the series that keeps position, speed and acceleration limits
    (less 3 %: the limits are checked on the design grid, and a peak may fall between its
    points)."""
    q, qd, qdd = exc.sample(t)
    dev = np.max(np.abs(q - exc.centre), axis=0)
    k = np.min(np.stack([amplitude / dev, max_speed / np.max(np.abs(qd), axis=0),
                         max_acceleration / np.max(np.abs(qdd), axis=0)]), axis=0) * 0.97
    return FourierExcitation(
        exc.centre, exc.a * k[:, None], exc.b * k[:, None], exc.period, exc.ramp, exc.duration
    )


__all__ = ['FourierExcitation', 'design_excitation']
