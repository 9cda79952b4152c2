"""The spatial mirror law of Rizzi & Koditschek 1992, eqs. (12)-(14). No ROS imports.

The law maps the ball's state w = (b, bdot) to a paddle configuration, q(t) = m(w(t)); the torque
controller needs (q, qd, qdd), so :meth:`MirrorLaw.reference` also returns the derivatives of m
along the ball's ballistic flight.

What we re-derived where the printed equations are garbled (each choice is checked by the closed
loop tests in ``test/test_mirror_law.py``):

* Ball centre vs paddle surface: eq. (6) maps paddle-*surface* points, but the ball centre sits one
  radius above the surface at impact, so the ball's joint-space position (eq. 12) is
  p^{-1}(b - r_ball e_z) with q3 = 0 (the vertical-paddle branch of Q*, section 3.1).
* eq. (13): eta = gamma b_z + 1/2 bdot_z^2 (the printed x subscripts are z), b_z the ball centre's
world z.
  rho_b is the signed horizontal radial coordinate of the ball in the arm's q1-rotated frame,
  rho_b = sin(theta_b) s_b + cos(theta_b) d_g  (= -sqrt(b_x^2 + b_y^2 - d2^2), negative: the paddle
  reaches along the rotated -x axis). The printed rho_b = sin(theta_b) s_b drops the d_g term; with
  it rho_b changes along a purely vertical flight (d/dt = -d_g thetadot_b), which makes the kappa01
  term push a vertical ball sideways and moves the fixed point off the set point. The exact radius
  has rhodot_b == 0 on every vertical flight.
* eq. (14): energy feedback enters as kappa0 + kappa1 (eta_bar - eta): the paddle's upward speed at
impact
  is kappa * |bdot_z| (derivation below), so too much energy must *lower* kappa. Written this way a
  positive kappa1 regulates and a large kappa1 gives the period-doubling of Fig. 4.
  (i) q1 = phi_b; (ii) q2 = -pi/2 - kappa (theta_b + pi/2) + kappa00 (rho_b - rho_bar) + kappa01
  rhodot_b; (iv) q3 = kappa10 (phi_b - phi_bar) + kappa11 phidot_b.

Why kappa0 = (1 - alpha) / (1 + alpha): with q1 = phi_b and q3 = 0 the paddle meets the ball where
q2 = theta_b, and with q2 + pi/2 = -kappa (theta_b + pi/2) that is theta_b = q2 = -pi/2: a
horizontal paddle. There dtheta_b/db_z = 1/s_b (the d_g terms cancel), so the paddle surface rises
at s_b qdot2 = -kappa bdot_z and eq. (3) gives bdot_z' = -bdot_z ((1 + alpha)(1 + kappa) - 1). A
vertical one-juggle (eq. 10) with eta = eta_bar is a fixed point iff (1 + alpha)(1 + kappa0) = 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from juggler_control.impact_model import GRAVITY, predict_ball, vertical_energy
from juggler_description.buehgler_kinematics import (
    BuehglerGeometry,
    default_datasheet,
    inverse_kinematics,
)

Array = np.ndarray

#: Ping-pong ball radius (m), docs/architecture.md.
BALL_RADIUS = 0.02
#: Restitution the default gains are tuned for.
DEFAULT_ALPHA = 0.8


def kappa0_for_restitution(alpha: float) -> float:
    """The kappa0 that makes eta = eta_bar a fixed point for restitution alpha (module
    docstring)."""
    return (1.0 - alpha) / (1.0 + alpha)


@dataclass(frozen=True)
class MirrorLawGains:
    """Gains of eq. (14). Defaults are tuned for alpha = 0.8 and a 0.6 m apex (tests give the
    margins).

    kappa0  (-):            mirror gain; must be kappa0_for_restitution(alpha) for the set point to
    be the
                            fixed point.
    kappa1  (s^2/m^2):      energy feedback; period two past ~0.105 at the default apex.
    kappa00 (rad/m), kappa01 (rad s/m):   radial position / velocity feedback (paddle pitch, q2).
    kappa10 (-),     kappa11 (s):         lateral (angle about joint 1) feedback (paddle roll, q3).
    """

    kappa0: float = kappa0_for_restitution(DEFAULT_ALPHA)
    kappa1: float = 0.04
    kappa00: float = -0.07
    kappa01: float = -0.14
    kappa10: float = 0.04
    kappa11: float = 0.06


@dataclass(frozen=True)
class MirrorLawSetPoint:
    """Set point of eq. (14): vertical energy eta_bar (m^2/s^2), radius rho_bar (m), angle phi_bar
    (rad)."""

    eta_bar: float
    rho_bar: float
    phi_bar: float


@dataclass(frozen=True)
class BallJointCoordinates:
    """The ball in joint space, eqs. (12)-(13), with the rates the law feeds back."""

    phi: float
    theta: float
    s: float
    rho: float
    eta: float
    phi_dot: float
    rho_dot: float


def _reachable_point(x: float, y: float, geom: BuehglerGeometry) -> tuple[float, float]:
    """Move a point inside the unreachable cylinder r < d2 (around joint 1) radially onto its wall.

    Keeps the law defined (and continuous) for balls the arm cannot reach; such a ball is lost
    anyway. Plain floats: the law runs ~3,000 times a second in real time, and numpy's per-call
    cost on 3-vectors is most of its time.
    """
    r = math.hypot(x, y)
    r_min = geom.d2 * (1.0 + 1e-6) + 1e-9
    if r >= r_min:
        return x, y
    cx, cy = (x / r, y / r) if r > 0.0 else (1.0, 0.0)
    return cx * r_min, cy * r_min


def ball_joint_coordinates(
    w: Array,
    geom: BuehglerGeometry | None = None,
    ball_radius: float = BALL_RADIUS,
    gravity: float = GRAVITY,
) -> BallJointCoordinates:
    """Eqs. (12)-(13): (phi_b, theta_b, s_b) = p^{-1}(b - r_ball e_z) at q3 = 0, rho_b, eta and the
    rates.

    phidot_b and rhodot_b are exact: with q3 = 0 they depend on the horizontal position only,
    phi_b = atan2(b_y, b_x) - atan2(d2, rho_b), rho_b = -sqrt(b_x^2 + b_y^2 - d2^2).
    """
    g = default_datasheet().geometry if geom is None else geom
    x, y, z, vx, vy, vz = (w.tolist() if isinstance(w, np.ndarray) else [float(v) for v in w])[:6]
    bx, by = _reachable_point(x, y, g)
    phi, theta, s = inverse_kinematics((bx, by, z - ball_radius), 0.0, g)
    r2 = bx * bx + by * by
    rho = math.sin(theta) * s + math.cos(theta) * g.dg  # = -sqrt(r2 - d2^2)
    rho_dot = (bx * vx + by * vy) / rho
    phi_dot = (bx * vy - by * vx + g.d2 * rho_dot) / r2
    return BallJointCoordinates(phi=phi, theta=theta, s=s, rho=rho,
                                eta=vertical_energy((x, y, z, vx, vy, vz), gravity),
                                phi_dot=phi_dot, rho_dot=rho_dot)


def set_point_from_apex(
    apex_height: float,
    apex_position: Array,
    geom: BuehglerGeometry | None = None,
    ball_radius: float = BALL_RADIUS,
    gravity: float = GRAVITY,
) -> MirrorLawSetPoint:
    """Set point of eq. (14) for a ball whose centre peaks at (x, y, apex_height), world frame.

    eta_bar = gamma * apex_height is eta (eq. 13) of the ball centre at rest at the apex; rho_bar
    and phi_bar are rho_b and phi_b of that point (they do not depend on its height).
    """
    apex = np.array([apex_position[0], apex_position[1], apex_height, 0.0, 0.0, 0.0])
    c = ball_joint_coordinates(apex, geom, ball_radius, gravity)
    return MirrorLawSetPoint(eta_bar=c.eta, rho_bar=c.rho, phi_bar=c.phi)


def mirror_law_position(w: Array, set_point: MirrorLawSetPoint, gains: MirrorLawGains,
                        geom: BuehglerGeometry | None = None, ball_radius: float = BALL_RADIUS,
                        gravity: float = GRAVITY) -> Array:
    """m(w) of eq. (14) (signs and structure as derived in the module docstring)."""
    c = ball_joint_coordinates(w, geom, ball_radius, gravity)
    kappa = gains.kappa0 + gains.kappa1 * (set_point.eta_bar - c.eta)
    q1 = c.phi                                                                          # (i)
    q2 = (-0.5 * math.pi - kappa * (c.theta + 0.5 * math.pi)                            # (ii)
          + gains.kappa00 * (c.rho - set_point.rho_bar) + gains.kappa01 * c.rho_dot)  # (iii)
    q3 = (
        gains.kappa10 * math.remainder(c.phi - set_point.phi_bar, 2 * math.pi)
        + gains.kappa11 * c.phi_dot
    )  # (iv)
    return np.array([q1, q2, q3])


#: Time step of the derivative stencil along the flight (s). Truncation ~ h^4, round-off ~ eps /
#: h^2.
DERIVATIVE_STEP = 2e-3
#: The stencil's offsets, in steps.
_STENCIL = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])


def flow_derivatives(
    func: Callable[[Array], Array],
    w: Array,
    h: float = DERIVATIVE_STEP,
    gravity: float = GRAVITY,
    flow: Callable[[Array, float, float], Array] = predict_ball,
) -> tuple[Array, Array, Array]:
    """f(w), d/dt f and d^2/dt^2 f along the ballistic flow of eq. (2), by 5-point central
    differences.

    Why differences and not analytic derivatives: q involves phidot_b and rhodot_b, so qdd needs
    third derivatives of eq. (6) -- long and error-prone by hand -- while the flow itself is known
    exactly (a polynomial in t), so the stencil's only error is its O(h^4) truncation (~1e-8 rad/s^2
    here, checked against a finer stencil in the tests). Angles are unwrapped against f(w) so a +-pi
    jump in q1 does not poison the stencil. ``flow(w, t, gravity)`` carries the state (the
    two-juggle passes both balls' flights); it is called once, on the batch of the five
    stencil states.
    """
    w = np.asarray(w, dtype=float)
    # the five flight states in one batch (``flow`` takes (5, n) states and (5,) intervals)
    states = flow(np.broadcast_to(w, (5, w.shape[-1])), _STENCIL * h, gravity)
    samples = np.array([func(x) for x in states], dtype=float)
    f0 = samples[2]
    fm2, fm1, _, fp1, fp2 = f0 + np.remainder(samples - f0 + math.pi, 2 * math.pi) - math.pi
    d1 = (fm2 - 8.0 * fm1 + 8.0 * fp1 - fp2) / (12.0 * h)
    d2 = (-fm2 + 16.0 * fm1 - 30.0 * f0 + 16.0 * fp1 - fp2) / (12.0 * h * h)
    return f0, d1, d2


@dataclass
class MirrorLaw:
    """The one-ball mirror law with its set point: ``reference(w) -> (q, qd, qdd)``."""

    apex_height: float = 0.6
    apex_position: tuple[float, float] = (0.0, 0.45)
    gains: MirrorLawGains = field(default_factory=MirrorLawGains)
    geom: BuehglerGeometry | None = None
    ball_radius: float = BALL_RADIUS
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        if self.geom is None:
            self.geom = default_datasheet().geometry
        self.set_point = set_point_from_apex(
            self.apex_height,
            np.asarray(self.apex_position),
            self.geom,
            self.ball_radius,
            self.gravity,
        )

    def position(self, w: Array) -> Array:
        """q = m(w), eq. (14)."""
        return mirror_law_position(
            w, self.set_point, self.gains, self.geom, self.ball_radius, self.gravity
        )

    def reference(self, w: Array) -> tuple[Array, Array, Array]:
        """(q, qd, qdd) of q(t) = m(w(t)) along the ball's ballistic flight through w."""
        return flow_derivatives(self.position, w, gravity=self.gravity)


__all__ = [
    'BALL_RADIUS',
    'DEFAULT_ALPHA',
    'DERIVATIVE_STEP',
    'BallJointCoordinates',
    'MirrorLaw',
    'MirrorLawGains',
    'MirrorLawSetPoint',
    'ball_joint_coordinates',
    'flow_derivatives',
    'kappa0_for_restitution',
    'mirror_law_position',
    'set_point_from_apex',
]
