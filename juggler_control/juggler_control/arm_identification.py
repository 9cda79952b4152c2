"""Identification of the arm's dynamic parameters from recorded motion (least squares). No ROS.

Given joint positions, velocities, accelerations and the torques that produced them,

    tau = Y_b(q, qd, qdd) beta        (base parameters, ``base_parameters``; friction included)

is solved for beta by weighted least squares (each joint's rows weighted by the inverse of its
residual standard deviation from an unweighted first pass: the joints' torques differ by an order
of magnitude, Gautier 1997). Before anything is fitted the data must determine beta:

* every joint must have moved (range and speed), else :class:`PoorExcitationError` names it;
* the condition number of the column-normalised base regressor must be below ``max_condition``,
  else :class:`PoorExcitationError` gives it and the base parameters the data leave undetermined.

The least-squares beta need not be physical. :func:`physically_consistent` finds link parameters
(positive masses, inertias diagonal in the link frame with positive second moments, so positive
definite and obeying the triangle inequality; friction >= 0) whose base parameters are closest to
beta in the data's own metric (the torque residual), with a small pull towards the nominal datasheet
that fixes only what the torques cannot see. That is what gets written.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from juggler_control.arm_parameter_file import ArmModel, check_physical
from juggler_control.base_parameters import BaseParameters, base_parameters
from juggler_control.dynamic_regressor import link_parameters, regressor
from juggler_description.serial_chain import RigidBody

Array = np.ndarray

#: Above this condition number of the normalised base regressor the data are rejected.
DEFAULT_MAX_CONDITION = 1000.0
#: A joint must sweep at least this range (rad) and reach this speed (rad/s) to count as excited.
MIN_JOINT_RANGE = 0.2
MIN_JOINT_SPEED = 0.3
#: Rows whose joint speed is below this (rad/s) are left out: Coulomb friction is undefined at rest,
#: and real (and MuJoCo's regularised) dry friction is not Fc sign(qd) near zero speed: with the
#: true parameters of a perturbed MuJoCo arm the torque residual was 0.68 N m RMS below 0.2 rad/s,
#: 0.01 above.
MIN_ROW_SPEED = 0.2


class PoorExcitationError(ValueError):
    """The data cannot determine the parameters; the message says why and what to change."""


@dataclass(frozen=True)
class MotionData:
    """Samples (N, dof) of q (rad), qd (rad/s), qdd (rad/s^2) and the applied torque tau (N m)."""

    q: Array
    qd: Array
    qdd: Array
    tau: Array

    def __post_init__(self) -> None:
        shapes = {a.shape for a in (self.q, self.qd, self.qdd, self.tau)}
        if len(shapes) != 1 or self.q.ndim != 2:
            raise ValueError(f'q, qd, qdd, tau must be (N, dof) arrays of one shape, got {shapes}')

    @classmethod
    def from_states(cls, t: Array, q: Array, qd: Array, tau: Array) -> MotionData:
        """Samples of a sampled-and-held torque: tau[k] acts from t[k] to t[k+1].

        The acceleration over that interval is (qd[k+1] - qd[k]) / dt (exact for a constant torque
        and a short interval), and it is paired with the interval's mid state.
        """
        t, q, qd, tau = (np.asarray(a, dtype=float) for a in (t, q, qd, tau))
        dt = np.diff(t)
        if len(t) < 3 or np.any(dt <= 0.0):
            raise ValueError('need at least 3 samples with increasing time stamps')
        return cls(
            0.5 * (q[1:] + q[:-1]),
            0.5 * (qd[1:] + qd[:-1]),
            np.diff(qd, axis=0) / dt[:, None],
            tau[:-1],
        )

    def select(self, mask: Array) -> MotionData:
        return MotionData(self.q[mask], self.qd[mask], self.qdd[mask], self.tau[mask])


@dataclass(frozen=True)
class BaseFit:
    """Least-squares base parameters, their standard errors, and how well the data determined
    them."""

    beta: Array
    std: Array
    condition: float
    weights: Array
    rms: Array

    def predict(self, base: BaseParameters, model: ArmModel, data: MotionData) -> Array:
        y = base.reduce(regressor(model.chain, data.q, data.qd, data.qdd))
        return y @ self.beta


def check_excitation(data: MotionData, names: tuple[str, ...]) -> None:
    """Every joint moved: a range of MIN_JOINT_RANGE and a speed of MIN_JOINT_SPEED."""
    spans = data.q.max(axis=0) - data.q.min(axis=0)
    speeds = np.max(np.abs(data.qd), axis=0)
    still = [
        f"{n} (range {s:.3f} rad, peak speed {v:.3f} rad/s)"
        for n, s, v in zip(names, spans, speeds)
        if s < MIN_JOINT_RANGE or v < MIN_JOINT_SPEED
    ]
    if still:
        raise PoorExcitationError(
            f"joint(s) that never moved enough: {', '.join(still)}; each joint needs a range of at "
            f"least "
            f"{MIN_JOINT_RANGE} rad and a speed of {MIN_JOINT_SPEED} rad/s: move them (a larger "
            f"excitation "
            f"amplitude, or check the joint is not braked or at its limit)"
        )


def _rows(base: BaseParameters, model: ArmModel, data: MotionData) -> tuple[Array, Array, Array]:
    """Stacked base regressor rows, torques and the joint of each row, moving rows only."""
    y = base.reduce(regressor(model.chain, data.q, data.qd, data.qdd))
    keep = np.abs(data.qd) >= MIN_ROW_SPEED
    joint = np.broadcast_to(np.arange(model.dof), data.q.shape)
    return y[keep], data.tau[keep], joint[keep]


def condition_number(y: Array) -> float:
    """Of the column-normalised regressor (a scale-free measure of the excitation)."""
    norms = np.linalg.norm(y, axis=0)
    if np.any(norms == 0.0):
        return float('inf')
    s = np.linalg.svd(y / norms, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0.0 else float('inf')


def _undetermined(y: Array, base: BaseParameters, count: int = 3) -> str:
    """The base parameters with most weight in the least-excited direction of the data."""
    norms = np.linalg.norm(y, axis=0)
    _, _, vt = np.linalg.svd(y / np.where(norms > 0.0, norms, 1.0), full_matrices=False)
    worst = np.argsort(-np.abs(vt[-1]))[:count]
    return ', '.join(base.names[i] for i in worst)


def fit_base(base: BaseParameters, model: ArmModel, data: MotionData,
             max_condition: float = DEFAULT_MAX_CONDITION) -> BaseFit:
    """Weighted least squares for the base parameters, after the excitation checks."""
    check_excitation(data, model.names)
    y, tau, joint = _rows(base, model, data)
    if len(tau) < 5 * base.count:
        raise PoorExcitationError(
            f'{len(tau)} usable torque samples for {base.count} base parameters: record for longer '
            f'(at least {5 * base.count}, better 100 times as many)')
    cond = condition_number(y)
    if not cond < max_condition:
        raise PoorExcitationError(
            f"the excitation does not determine the parameters: condition number {cond:.3g} of the "
            f"normalised base regressor exceeds {max_condition:g}; least determined: "
            f"{_undetermined(y, base)}. Use a richer excitation (more harmonics, larger amplitudes "
            f"and "
            "accelerations on every joint, a longer run) or a higher --max-condition if you "
            f"accept it"
        )
    beta, *_ = np.linalg.lstsq(y, tau, rcond=None)
    resid = tau - y @ beta
    sigma = np.array([np.sqrt(np.mean(resid[joint == j] ** 2)) for j in range(model.dof)])
    sigma = np.maximum(sigma, 1e-9 * max(1.0, float(np.abs(tau).max())))
    w = 1.0 / sigma[joint]
    beta, *_ = np.linalg.lstsq(y * w[:, None], tau * w, rcond=None)
    resid = tau - y @ beta
    dof_left = max(1, len(tau) - base.count)
    info = (y * w[:, None]).T @ (y * w[:, None])
    scale = float(np.sum((resid * w) ** 2) / dof_left)
    std = np.sqrt(np.maximum(np.diag(np.linalg.pinv(info)) * scale, 0.0))
    rms = np.array([np.sqrt(np.mean(resid[joint == j] ** 2)) for j in range(model.dof)])
    return BaseFit(beta, std, cond, 1.0 / sigma, rms)


# --- the physically consistent fit ------------------------------------------------------------

#: Per link: log m, com (m), log of the three second moments of the mass about the com (kg m^2);
#: then the friction coefficients themselves, kept >= 0 by projection (a square root or a log would
#: have no gradient at, or never reach, the zero a frictionless joint has).
_PHYSICAL_PER_LINK = 7
#: Scales of the pull towards the nominal datasheet (log mass, com m, log second moment).
_PRIOR_SCALE = np.array([1.0, 0.05, 0.05, 0.05, 1.0, 1.0, 1.0])


def _second_moments(inertia_diag: Array) -> Array:
    """Diagonal second moments S of the mass about the com from the principal inertia: I = tr(S) 1 -
    S."""
    half_trace = 0.5 * float(np.sum(inertia_diag))
    return np.maximum(half_trace - np.asarray(inertia_diag, dtype=float), 1e-12)


def _body(x: Array) -> RigidBody:
    s = np.exp(x[4:7])
    return RigidBody(float(np.exp(x[0])), x[1:4].copy(), np.diag(s.sum() - s))


def _encode(model: ArmModel) -> Array:
    parts = []
    for j in model.chain.joints:
        inertia = np.diag(np.asarray(j.link.inertia, dtype=float))
        parts.append(
            np.concatenate([[np.log(j.link.mass)], j.link.com, np.log(_second_moments(inertia))])
        )
    return np.concatenate(parts + [np.maximum(np.concatenate([model.damping, model.coulomb]), 0.0)])


def _decode(model: ArmModel, x: Array) -> tuple[list[RigidBody], Array, Array]:
    n = len(model.chain.joints)
    links = [_body(x[_PHYSICAL_PER_LINK * i:_PHYSICAL_PER_LINK * (i + 1)]) for i in range(n)]
    friction = x[_PHYSICAL_PER_LINK * n:]
    return links, friction[:model.dof], friction[model.dof:]


def _theta(model: ArmModel, x: Array) -> Array:
    links, damping, coulomb = _decode(model, x)
    phi = np.concatenate([link_parameters(b) for b in links]) + model.fixed_theta
    return np.concatenate([phi, damping, coulomb])


@dataclass(frozen=True)
class PhysicalFit:
    """The written model, its base parameters, and how far they are from the least-squares ones."""

    model: ArmModel
    beta: Array
    gap: float          # RMS weighted torque residual added by consistency, relative to the LS one
    iterations: int


def physically_consistent(base: BaseParameters, nominal: ArmModel, data: MotionData, fit: BaseFit,
                          prior_weight: float = 1e-4, iterations: int = 100) -> PhysicalFit:
    """Physical link parameters and friction whose torques match the data as the LS fit does.

    Minimises |L (B theta(x) - beta_LS)|^2 + prior_weight^2 |L|_F^2/p |(x - x_nominal) / scale|^2
    over the physical coordinates x (Levenberg-Marquardt, numerical Jacobian), L the Cholesky factor
    of the weighted information matrix Y_b^T W^2 Y_b: the first term is the weighted torque residual
    in excess of the LS one, the second decides only the directions the data leave free.
    """
    y, tau, joint = _rows(base, nominal, data)
    w = fit.weights[joint]
    _, r = np.linalg.qr(y * w[:, None])
    x0 = _encode(nominal)
    friction = slice(_PHYSICAL_PER_LINK * len(nominal.chain.joints), None)

    def project(x: Array) -> Array:
        x = x.copy()
        x[friction] = np.maximum(x[friction], 0.0)
        return x

    scale = np.concatenate(
        [np.tile(_PRIOR_SCALE, len(nominal.chain.joints)), np.full(2 * nominal.dof, 0.3)]
    )
    prior = prior_weight * np.linalg.norm(r) / np.sqrt(base.count)

    def residual(x: Array) -> Array:
        return np.concatenate(
            [r @ (base.of(_theta(nominal, x)) - fit.beta), prior * (x - x0) / scale]
        )

    x, lam = x0.copy(), 1e-3
    ls_friction = [
        i for i, name in enumerate(base.names) if name.endswith((".viscous", ".coulomb"))
    ]
    x[friction] = np.maximum(fit.beta[ls_friction], 0.0)   # friction columns are base parameters
    f = residual(x)
    cost = float(f @ f)
    it = 0
    for it in range(1, iterations + 1):
        h = 1e-7 * np.maximum(1.0, np.abs(x))
        jac = np.column_stack(
            [
                (residual(x + hi * e) - residual(x - hi * e)) / (2.0 * hi)  # exact: f is smooth
                for hi, e in zip(h, np.eye(len(x)))
            ]
        )
        g, a = jac.T @ f, jac.T @ jac
        improved = False
        while lam < 1e12:
            step = project(x + np.linalg.solve(a + lam * np.diag(np.diag(a) + 1e-12), -g)) - x
            f_new = residual(x + step)
            cost_new = float(f_new @ f_new)
            if cost_new < cost:
                x, f, lam, improved = x + step, f_new, max(lam / 3.0, 1e-9), True
                done = cost - cost_new < 1e-12 * cost
                cost = cost_new
                break
            lam *= 4.0
        if not improved or done:
            break
    links, damping, coulomb = _decode(nominal, x)
    check_physical(links, damping, coulomb)
    model = nominal.with_links(links, damping, coulomb)
    beta = base.of(_theta(nominal, x))
    ls = tau - y @ fit.beta
    phys = tau - y @ beta
    gap = (
        float(np.sqrt(np.mean((phys * w) ** 2)) / max(1e-15, np.sqrt(np.mean((ls * w) ** 2)))) - 1.0
    )
    return PhysicalFit(model, beta, gap, it)


def torque_rms(
    base: BaseParameters, model: ArmModel, data: MotionData, beta: Array | None = None
) -> Array:
    """Per-joint RMS of tau - predicted over moving rows (beta default: the model's own)."""
    beta = base.of(model.theta()) if beta is None else beta
    y = base.reduce(regressor(model.chain, data.q, data.qd, data.qdd))
    resid = data.tau - y @ beta
    keep = np.abs(data.qd) >= MIN_ROW_SPEED
    return np.array([np.sqrt(np.mean(resid[keep[:, j], j] ** 2)) for j in range(model.dof)])


def identify(nominal: ArmModel, data: MotionData, max_condition: float = DEFAULT_MAX_CONDITION
             ) -> tuple[BaseParameters, BaseFit, PhysicalFit]:
    """The whole fit: base parameters of the nominal chain, least squares, physical consistency."""
    base = base_parameters(nominal.chain)
    fit = fit_base(base, nominal, data, max_condition)
    return base, fit, physically_consistent(base, nominal, data, fit)


__all__ = [
    'DEFAULT_MAX_CONDITION',
    'BaseFit',
    'MotionData',
    'PhysicalFit',
    'PoorExcitationError',
    'check_excitation',
    'condition_number',
    'fit_base',
    'identify',
    'physically_consistent',
    'torque_rms',
]
