"""The controller's rigid-body model: :class:`ChainDynamics` with the project's gravity. No ROS.

The model itself (RNEA, M(q), bias, forward dynamics) is ``juggler_description.chain_dynamics``,
shared with the numpy hardware driver; here it only gets ``juggler_interfaces.ballistics``'s
gravity as its default.
"""

from __future__ import annotations

import numpy as np

from juggler_control.impact_model import GRAVITY
from juggler_description.chain_dynamics import ChainDynamics
from juggler_description.serial_chain import SerialChain


class SerialChainDynamics(ChainDynamics):
    """:class:`ChainDynamics` of ``chain``, gravity ``GRAVITY`` unless told otherwise."""

    def __init__(
        self, chain: SerialChain, damping: np.ndarray | None = None, gravity: float = GRAVITY
    ) -> None:
        super().__init__(chain, damping, gravity)


__all__ = ['SerialChainDynamics']
