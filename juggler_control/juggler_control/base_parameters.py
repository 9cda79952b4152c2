"""Base parameters of a serial chain: the combinations of link parameters the torques determine.

Not every standard parameter (``dynamic_regressor``) changes a joint torque: link 1 of an arm whose
first axis is vertical shows only its Izz, and the parameters of a link rigid on another (a locked
joint) appear only in sums. The *base parameters* (Gautier & Khalil 1990) are a minimal set of
independent linear combinations beta = B theta with Y theta = Y_b beta for every motion.

They are found numerically: the regressor is sampled at random states (any excitation of the
structure will do; this says nothing about a particular data set), its columns are normalised, and a
greedy Gram-Schmidt keeps a column when it is not (to ``tolerance``) a combination of those kept
before; the others are expressed through the kept ones, W_d = W_b K, so beta = theta_b + K theta_d.
No ROS imports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from juggler_control.dynamic_regressor import parameter_names, regressor
from juggler_description.serial_chain import SerialChain

Array = np.ndarray

#: A column is dependent when less than this fraction of it is outside the span of the kept ones.
DEPENDENCE_TOLERANCE = 1e-8


@dataclass(frozen=True)
class BaseParameters:
    """beta = matrix @ theta; the regressor of beta is the full regressor's ``independent``
    columns."""

    independent: tuple[int, ...]
    matrix: Array
    names: tuple[str, ...]
    full_names: tuple[str, ...]

    @property
    def count(self) -> int:
        return len(self.independent)

    def of(self, theta: Array) -> Array:
        """The base parameters of full parameters theta (rigid body then friction)."""
        return self.matrix @ np.asarray(theta, dtype=float)

    def reduce(self, y_full: Array) -> Array:
        """The base regressor: the independent columns of a full regressor (..., p)."""
        return y_full[..., list(self.independent)]

    def describe(self, index: int) -> str:
        """'joint2.mcx + 0.12 joint3.m ...': which combination base parameter ``index`` is."""
        row = self.matrix[index]
        terms = [
            f"{'+' if v > 0 else '-'} {abs(v):.4g} {name}" if abs(v - 1.0) > 1e-12 else f"+ {name}"
            for v, name in zip(row, self.full_names)
            if abs(v) > 1e-12
        ]
        text = ' '.join(terms)
        return text[2:] if text.startswith('+ ') else text


def full_parameter_names(chain: SerialChain) -> tuple[str, ...]:
    """Names of the full parameter vector: the links' standard parameters, then D_i and Fc_i."""
    active = [chain.joints[i].name for i in chain.active]
    return tuple(
        parameter_names(chain) + [f"{n}.viscous" for n in active] + [f"{n}.coulomb" for n in active]
    )


def base_parameters(chain: SerialChain, samples: int = 200, seed: int = 0,
                    tolerance: float = DEPENDENCE_TOLERANCE) -> BaseParameters:
    """The chain's base parameters, from its regressor at ``samples`` random states."""
    rng = np.random.default_rng(seed)
    dof = chain.dof
    q = rng.uniform(-np.pi, np.pi, (samples, dof))
    qd = rng.normal(0.0, 2.0, (samples, dof))
    qdd = rng.normal(0.0, 5.0, (samples, dof))
    w = regressor(chain, q, qd, qdd).reshape(samples * dof, -1)
    norms = np.linalg.norm(w, axis=0)
    scale = float(norms.max())
    kept: list[int] = []
    basis: list[Array] = []
    for j in range(w.shape[1]):
        if norms[j] <= tolerance * scale:
            continue
        v = w[:, j] / norms[j]
        for _ in range(2):  # Gram-Schmidt twice: orthogonal to rounding
            for b in basis:
                v = v - (b @ v) * b
        if np.linalg.norm(v) > tolerance ** 0.5:
            kept.append(j)
            basis.append(v / np.linalg.norm(v))
    w_b = w[:, kept]
    k, *_ = np.linalg.lstsq(w_b, w, rcond=None)  # W = W_b K exactly: K's kept rows are the identity
    k[np.abs(k) < 1e-10] = 0.0
    names = full_parameter_names(chain)
    return BaseParameters(tuple(kept), k, tuple(names[j] for j in kept), names)


__all__ = ['DEPENDENCE_TOLERANCE', 'BaseParameters', 'base_parameters', 'full_parameter_names']
