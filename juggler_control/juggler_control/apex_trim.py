"""Integral trim of the mirror law's aim point from the observed apex (issue 16, item 7). No ROS.

Why the law needs it: eq. (14) has the set point as its fixed point only for the impact its
derivation assumes (mirror_law's docstring): restitution exactly alpha, the paddle surface exactly
where the reference puts it, level at the impact. A real paddle (and the simulated one, tracked
by a torque loop) departs from that by small amounts that are the same at every impact -- the
arm's recoil lowers the effective restitution, a tracking lag of q2 meets the ball a little off
the level pose, which tilts the normal radially -- and a constant departure of the impact map
moves the fixed point by a constant: the apex is biased, with a spread far smaller than the bias.
The mirror law's own feedback cannot remove it: its gains act on the error from the point it
aims at, and a bias is exactly an error from that point that the closed loop holds constant.

So the law aims at a = p + u instead of the set point p, and after each flight moves u by the
apex error the observer measured:

    u_{n+1} = u_n + k (p - A_n)     (A_n: apex of flight n, from the observer's state)     (T1)

Near the set point the closed loop's apex is A = a + beta (beta the bias, constant there), so
at rest p - A = -(u + beta) = 0: the apex is on the set point. Per flight, once the law has
settled on its aim point, (T1) is e_{n+1} = (1 - k) e_n for e = u + beta, stable for 0 < k < 2;
the law's own horizontal loop takes a few flights to follow a moved aim point, so k is well below
1 (the default 0.25: the bias decays to 5 % in about 10 flights, and the apex noise it passes on
is sqrt(k / (2 - k)) = 0.38 of the per-flight measurement noise).

A flight far from the set point (``gate``: a kick, the first flights after a drop or a set point
change) says what the law is correcting, not what the bias is: it is not integrated. The trim is
clamped at ``max_trim`` per axis. The apex A_n is the apex of the ballistic flight through the
observer's first state after the vertical velocity changed sign (b + bdot_xy t, z + 1/2 g t^2 with
t = bdot_z / g <= 0: exact for the drag-free flight model, whatever the tick).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from juggler_control.impact_model import GRAVITY

Array = np.ndarray


def observed_apex(w: Array, gravity: float = GRAVITY) -> Array:
    """World (x, y, z) of the apex of the ballistic flight through w (eq. 2)."""
    w = np.asarray(w, dtype=float)
    t = float(w[5]) / gravity          # time since (<= 0) or until the apex
    return np.array([w[0] + w[3] * t, w[1] + w[4] * t, w[2] + 0.5 * gravity * t * t])


@dataclass
class ApexTrim:
    """(T1) for one set point: ``aim(p)`` is where the law aims, ``update(p, w_prev, w)`` learns.

    gain k (-), gate (m: larger apex errors, per axis group, are transients), max_trim (m per axis).
    """

    gain: float = 0.25
    gate: float = 0.03
    max_trim: float = 0.05
    offset: Array = field(default_factory=lambda: np.zeros(3))
    flights: int = 0          # apexes integrated
    gated: int = 0            # apexes left out by the gate

    def __post_init__(self) -> None:
        if not 0.0 <= self.gain < 2.0:
            raise ValueError(f'apex trim gain must be in [0, 2) for (T1) to converge, got '
                             f'{self.gain}')

    def aim(self, set_point: Array) -> Array:
        """a = p + u: the apex (x, y, z) the mirror law is given."""
        return np.asarray(set_point, dtype=float) + self.offset

    def update(self, set_point: Array, w_prev: Array, w: Array,
               gravity: float = GRAVITY) -> Array | None:
        """One step of (T1) if the ball passed its apex between the states w_prev and w (one
        tick apart, same track); returns the observed apex it integrated, else None."""
        if not (w_prev[5] > 0.0 >= w[5]):
            return None
        apex = observed_apex(w, gravity)
        error = np.asarray(set_point, dtype=float) - apex
        if abs(error[2]) > self.gate or np.hypot(error[0], error[1]) > self.gate:
            self.gated += 1
            return None
        self.offset = np.clip(self.offset + self.gain * error, -self.max_trim, self.max_trim)
        self.flights += 1
        return apex


__all__ = ['ApexTrim', 'observed_apex']
