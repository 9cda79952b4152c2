"""Adaptive inverse dynamics (Slotine & Li 1987; Whitcomb, Rizzi & Koditschek 1993). No ROS imports.

Rizzi & Koditschek 1992 (sec. 2.4) identified the Buehgler arm's dynamics with "an adaptive version
of the inverse dynamics algorithm ... as a part of the calibration procedure for the machine". The
controller tracks a reference q_d(t) with the model's own estimate beta_hat of the base parameters:

    e = q - q_d,  s = e_dot + Lambda e,  v = qd_d - Lambda e (the reference velocity), a = v_dot
    tau = Y(q, qd, v, a) beta_hat - K_D s                                   (Y: Slotine-Li
    regressor) beta_hat_dot = -Gamma Y(q, qd, v, a)^T s

With M_dot - 2C skew (``dynamic_regressor.slotine_li_regressor`` uses the Christoffel C), the
Lyapunov function 1/2 s^T M s + 1/2 beta_tilde^T Gamma^-1 beta_tilde does not increase, s -> 0, and
with a persistently exciting reference beta_hat -> beta: the converged estimate is the calibration.
Coulomb friction enters as Fc sign(v) (the reference velocity), which is bounded and dissipative
enough in practice; D v is dissipative.

:func:`run_adaptive` closes the loop on a plant (a function taking the torque, returning the next
state) at the control rate and records what the least-squares fit needs, so one run gives both
estimates side by side.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from juggler_control.base_parameters import BaseParameters
from juggler_control.dynamic_regressor import slotine_li_regressor
from juggler_control.excitation_trajectory import FourierExcitation
from juggler_description.serial_chain import SerialChain

Array = np.ndarray


@dataclass
class AdaptiveInverseDynamics:
    """The adaptive law above; ``beta`` is the running estimate (updated by :meth:`torque`)."""

    chain: SerialChain
    base: BaseParameters
    beta: Array
    gamma: Array             # adaptation gains (diagonal of Gamma), one per base parameter
    kd: Array                # K_D (N m s / rad), per joint
    lam: Array               # Lambda (1/s), per joint
    torque_max: Array

    #: control periods in which a joint's torque was clipped (the estimate was held)
    saturated: int = 0

    def torque(
        self, q: Array, qd: Array, q_d: Array, qd_d: Array, qdd_d: Array, dt: float
    ) -> Array:
        """The clipped torque for this control period; integrates beta_hat over dt (explicit
        Euler), except in a period whose torque is clipped: the adaptation law assumes tau was
        applied, and integrating s while the drive saturates winds beta_hat up (seen on the wall
        arm: all five joints at their limits 0.4 s in, the estimate 55x off)."""
        e, ed = q - q_d, qd - qd_d
        s = ed + self.lam * e
        v, a = qd_d - self.lam * e, qdd_d - self.lam * ed
        y = self.base.reduce(slotine_li_regressor(self.chain, q[None], qd[None], v[None], a[None]))[
            0
        ]
        tau = y @ self.beta - self.kd * s
        clipped = np.clip(tau, -self.torque_max, self.torque_max)
        if np.array_equal(clipped, tau):
            self.beta = self.beta - dt * self.gamma * (y.T @ s)
        else:
            self.saturated += 1
        return clipped


def adaptation_gains(y: Array, mass_diagonal: Array, bandwidth: float) -> Array:
    """Gamma (one gain per base parameter) from the base regressor ``y`` (N, dof, p) along the
    reference and the joints' inertias M_jj.

    Near the reference each joint's sliding variable obeys M_jj s'' + K_D s' + (Y Gamma Y^T)_jj s
    ~ 0 (the estimate's error acts as an integral of s): the adaptation is a spring of frequency
    sqrt((Y Gamma Y^T)_jj / M_jj). With Gamma_k = bandwidth^2 / (p mean_n sum_j Y_njk^2 / M_jj)
    that frequency is at most ``bandwidth`` on average on every joint, so the light wrist is
    adapted as gently as the shoulder. (Normalising by mean(Y_k^2) alone, as first done for the
    Buehgler, leaves the joint's inertia out: on the wall arm's racket-roll joint, M_jj ~ 7e-4 kg
    m^2, the spring was ~60 rad/s against K_D / M_jj = 20 /s and the estimate diverged.)
    """
    y = np.asarray(y, dtype=float)
    m = np.asarray(mass_diagonal, dtype=float)
    weight = np.mean(np.sum(y**2 / m[None, :, None], axis=1), axis=0)
    return bandwidth**2 / (y.shape[-1] * np.maximum(weight, 1e-12 * weight.max()))


@dataclass
class AdaptiveRun:
    """Recorded samples (per control period) and the estimate's history."""

    t: list[float] = field(default_factory=list)
    q: list[Array] = field(default_factory=list)
    qd: list[Array] = field(default_factory=list)
    tau: list[Array] = field(default_factory=list)
    error: list[Array] = field(default_factory=list)
    beta: list[Array] = field(default_factory=list)

    def arrays(self) -> tuple[Array, Array, Array, Array]:
        return np.array(self.t), np.array(self.q), np.array(self.qd), np.array(self.tau)


def run_adaptive(
    controller: AdaptiveInverseDynamics,
    plant: Callable[[Array, float], tuple[Array, Array]],
    q0: Array,
    qd0: Array,
    reference: FourierExcitation,
    rate: float = 500.0,
    record_every: int = 50,
) -> AdaptiveRun:
    """Track ``reference`` for its duration on ``plant(tau, dt) -> (q, qd)`` (it holds tau for
    dt)."""
    dt = 1.0 / rate
    q, qd = np.asarray(q0, dtype=float), np.asarray(qd0, dtype=float)
    run = AdaptiveRun()
    steps = int(reference.duration * rate)
    for k in range(steps):
        t = k * dt
        q_d, qd_d, qdd_d = (x[0] for x in reference.sample(np.array([t])))
        tau = controller.torque(q, qd, q_d, qd_d, qdd_d, dt)
        run.t.append(t)
        run.q.append(q)
        run.qd.append(qd)
        run.tau.append(tau)
        run.error.append(q - q_d)
        if k % record_every == 0:
            run.beta.append(controller.beta.copy())
        q, qd = plant(tau, dt)
    run.beta.append(controller.beta.copy())
    return run


__all__ = ['AdaptiveInverseDynamics', 'AdaptiveRun', 'adaptation_gains', 'run_adaptive']
