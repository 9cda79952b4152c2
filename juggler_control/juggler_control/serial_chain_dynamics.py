"""The controller's rigid-body model: :class:`ChainDynamics` with the project's gravity. No ROS.

The model itself (RNEA, M(q), bias, forward dynamics) is ``juggler_description.chain_dynamics``,
shared with the numpy hardware driver; here it only gets ``juggler_interfaces.ballistics``'s
gravity as its default. :class:`FloatChainDynamics` is the same model with the RNEA pass in plain
floats (``juggler_description.float_chain``), for the wall arm's torque loop (issue 11).
"""

from __future__ import annotations

import numpy as np

from juggler_control.impact_model import GRAVITY
from juggler_description.chain_dynamics import ChainDynamics
from juggler_description.float_chain import float_chain
from juggler_description.serial_chain import SerialChain


class SerialChainDynamics(ChainDynamics):
    """:class:`ChainDynamics` of ``chain``, gravity ``GRAVITY`` unless told otherwise."""

    def __init__(
        self, chain: SerialChain, damping: np.ndarray | None = None, gravity: float = GRAVITY
    ) -> None:
        super().__init__(chain, damping, gravity)


class FloatChainDynamics(SerialChainDynamics):
    """:class:`SerialChainDynamics` with ``rnea`` (so inverse dynamics, bias, C qd, N) in plain
    floats: numpy's per-call overhead on 3-vectors dominates the numpy pass (a test pins the two
    to 1e-12). Its frames are the chain's shared ``float_chain`` ones: at a q the racket kinematics
    just had, no second forward-kinematics pass."""

    def rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, gravity: bool = True
             ) -> np.ndarray:
        return np.array(float_chain(self.chain).rnea(q, qd, qdd,
                                                     self.gravity if gravity else 0.0))


__all__ = ['FloatChainDynamics', 'SerialChainDynamics']
