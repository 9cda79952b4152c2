"""A joint reference carried past its own stamp while the next one is late (real time).

In real time the observer publishes each frame's states a little ahead on the tick grid (its
``realtime_horizon``), and the law turns them into one reference per tick. When a frame comes
late, or is lost at a saturated camera, the controller reaches ticks no reference covers yet.
Tracking the newest reference's position there (a hold) stops the arm for that moment: in the
middle of a swing towards an impact that is a missed strike. The reference is a smooth function
of the ball's ballistic flight (the mirror law, Rizzi & Koditschek eq. (5); the wall law's
racket reference), so its own second-order Taylor expansion, constant acceleration from the
newest reference, is a good prediction over the few tens of milliseconds of a late frame: its
error grows with the reference's jerk as dt^3 / 6. Past ``reference_timeout`` the controller
holds instead (a safe stop: no frames are coming).
"""

from __future__ import annotations

import numpy as np

Reference = tuple[np.ndarray, np.ndarray, np.ndarray]


def extrapolate_reference(reference: Reference, dt: float) -> Reference:
    """``reference`` (q, qd, qdd) carried ``dt`` s on at its constant acceleration.

    q + qd dt + qdd dt^2 / 2, qd + qdd dt, qdd: exact for a reference of constant acceleration.
    """
    if not np.isfinite(dt) or dt < 0.0:
        raise ValueError(f'dt must be a finite time >= 0 s past the reference, got {dt!r}')
    q, qd, qdd = reference
    return q + dt * qd + (0.5 * dt * dt) * qdd, qd + dt * qdd, qdd
