"""The spatial two-juggle of Rizzi & Koditschek 1992, sec. 3.3, eqs. (15)-(16), with phase
regulation.

No ROS imports. Two mirror laws (eq. 14, :mod:`juggler_control.mirror_law`), one per ball, each with
its own set point, are blended by an analytic switch s in [0, 1]:

    m_II(w0, w1) = s(w0, w1) m_0(w0, w1) + (1 - s(w0, w1)) m_1(w1, w0)                          (15)

Recovered from the OCR'd text (the prose beside it fixes every symbol):

* phase  epsilon(w) = -bdot_z / sqrt(2 eta), eta the ball's vertical energy *above its impact
  height*: eta = gamma (b_z - z_c) + 1/2 bdot_z^2, z_c the ball-centre height at impact (paddle
  surface dg plus one radius at the horizontal paddle of the set point). sqrt(2 eta) is the speed
  the ball has at z_c, so epsilon is -1 right after impact, 0 at the apex and 1 right before impact
  (the prose), and it is *linear in time* during a flight: epsilon = -1 + 2 t / T, T = 2 sqrt(2 eta)
  / gamma the flight time. (The printed subscript x is z, as in eq. 13.)
* urgency  sigma(eps) = 1/2 (1 - cos(2 atan(kc (y + ka y^3)))),  y = kb + tan(eps pi / 2).
  This is the printed formula; 1/2(1 - cos 2u) = sin^2 u = z^2 / (1 + z^2) with z = kc (y + ka y^3),
  so sigma -> 1 as eps -> +-1 (the ball next to the paddle, just before *or just after* an
  impact) and sigma = 0 where y = 0, eps = -(2/pi) atan(kb): with kb > 0 during the rise, before
  the apex ("0 as it rises to its apex").
* switch  s = (1 - sigma_1) / (2 - sigma_0 - sigma_1)                                          (16)
  maps the unit box onto [0, 1] with s = 1 when sigma_0 = 1 and s = 0 when sigma_1 = 1. At the
  corner sigma_0 = sigma_1 = 1 it is 0/0; we add `switch_floor` to both the numerator's terms,
  s = (1 - sigma_1 + d) / (2 - sigma_0 - sigma_1 + 2 d), which leaves s in [0, 1] and gives 1/2
  there. Near an impact of ball i, 1 - sigma_i ~ 1 / z^2 -> 0 faster than any power of the time to
  impact of eps, so s -> (i == 0) with zero slope: at the impact the paddle moves exactly as m_i
  says.
* **Close impacts (what broke the in-phase release).** When the two balls come down a few tens of
  ms apart, s swings from 1 to 0 between their impacts and the reference swings the paddle from
  ball 0's pose to ball 1's in that time: faster than the arm can follow, so ball 1 meets a paddle
  still rolling (seen: 15 ms apart, the normal 74 mrad off, ball 1 sent 0.52 m/s sideways). With
  d_i = (1 - |eps_i|) T_i / 2 the time from ball i to its nearest impact (past or next; continuous,
  0 at an impact), delta = d_0 + d_1 equals the gap between the two impacts while the paddle is
  between them and is larger everywhere else. The switch is compressed toward 1/2 while delta is
  shorter than ``min_gap`` (the shortest swing from one ball's pose to the other's the law asks of
  the arm):

      s' = 1/2 + (s - 1/2) r(delta / min_gap),   r(u) = 3 u^2 - 2 u^3 (u < 1), 1 (u >= 1),

  so both balls of a close pair are struck with poses near the mean of their two laws (at
  simultaneous impacts exactly the mean, as eq. 16's corner already gave) and the reference stays
  continuous (r is C1); impacts further apart than ``min_gap`` (all of steady two-juggling,
  T / 2 apart) see eq. (16) unchanged.

**Phase regulation (what sec. 4 says is missing).** With each mirror law driving its ball's energy
to its set point, the two flight times are equal, T, and nothing acts on the *timing* of the two
balls. Let x = g / T - 1/2 be the error of the gap g from an impact of ball i to the next impact of
ball j (anti-phase: g = T / 2, x = 0). If ball i's flight after its impact lasts T (1 + delta_i),
the next gap, from j's impact to i's next impact, is T_i - g, so

    x' = delta_i - x.                                                                        (PR1)

With delta = 0 (pure eqs. 15-16) x' = -x: the phase error is *neutral* -- it flips sign and keeps
its size for ever, so a release near in-phase stays near in-phase and the balls fall together. With
delta_i = c x, x' = (c - 1) x: anti-phase is a stable fixed point for 0 < c < 2, deadbeat at c = 1.
The flight time is set by the energy: T proportional to sqrt(eta), so delta_i = c x needs
eta_bar_i = eta_nom (1 + 2 c x) (first order). The law measures x continuously from the two phases:
ball i reaches the paddle after (1 - eps_i) T_i / 2, and by then ball j's phase has advanced to

    e_ij = eps_j + (1 - eps_i) T_i / T_j       (wrapped into [-1, 1); e_ij = -2 x).            (PR2)

e_ij is constant between impacts when T_i = T_j (both phases advance at 2 / T), so the trim does not
move the reference during a flight. The trimmed energy set point of ball i (above z_c) is

    eta_bar_i = eta_nom_i (1 - c sin(pi e_ij) / pi),   clipped to +- max_trim,                 (PR3)

sin(pi e)/pi = e near anti-phase (slope c) and -> 0 at in-phase (e = +-1), where the wrap of
e jumps: the trim is continuous everywhere. The mirror law does not reach a new eta_bar in one hit
(kappa1 feedback: about 80 % per impact at the default gains), so the loop gain is ~0.8 c; the
default c = 1 puts the multiplier of (PR1) near -0.2 per impact. Tests in
``test/test_two_juggle.py`` prove this in closed loop with an ideal paddle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from juggler_control.impact_model import GRAVITY, predict_ball
from juggler_control.mirror_law import (
    BALL_RADIUS,
    DERIVATIVE_STEP,
    MirrorLaw,
    MirrorLawGains,
    flow_derivatives,
    mirror_law_position,
)
from juggler_description.buehgler_kinematics import BuehglerGeometry, default_datasheet

Array = np.ndarray


def impact_height(geom: BuehglerGeometry, ball_radius: float = BALL_RADIUS) -> float:
    """Ball-centre world z at an impact on the horizontal paddle (q2 = -pi/2): dg + r_ball."""
    return geom.dg + ball_radius


def relative_energy(w: Array, z_c: float, gravity: float = GRAVITY) -> float:
    """eta above the impact height: gamma (b_z - z_c) + 1/2 bdot_z^2 (m^2/s^2)."""
    return gravity * (float(w[2]) - z_c) + 0.5 * float(w[5]) ** 2


def phase(w: Array, z_c: float, gravity: float = GRAVITY, clip: bool = True) -> float:
    """epsilon(w) = -bdot_z / sqrt(2 eta) of sec. 3.3: -1 after impact, 0 at the apex, 1 before
    impact.

    Clipped to [-1, 1] (a ball below z_c is past its impact: 1 falling, -1 rising). Unclipped it
    goes on linearly past z_c, which keeps (PR2) smooth across the derivative stencil of an impact.
    """
    eta = relative_energy(w, z_c, gravity)
    vz = float(w[5])
    if eta <= 1e-12:
        return 1.0 if vz <= 0.0 else -1.0
    eps = -vz / math.sqrt(2.0 * eta)
    return min(1.0, max(-1.0, eps)) if clip else eps


def flight_time(w: Array, z_c: float, gravity: float = GRAVITY) -> float:
    """T = 2 sqrt(2 eta) / gamma: the time from z_c back to z_c of the flight through w (s)."""
    return 2.0 * math.sqrt(2.0 * max(relative_energy(w, z_c, gravity), 0.0)) / gravity


@dataclass(frozen=True)
class SwitchGains:
    """Shape of the urgency sigma (sec. 3.3): ka (cubic), kb (shift of its zero), kc (steepness)."""

    ka: float = 0.0
    kb: float = 0.3
    kc: float = 1.0
    switch_floor: float = 1e-6
    #: impacts of the two balls closer than this (s) are struck with one blended pose (0: off)
    min_gap: float = 0.05


def urgency(eps: float, g: SwitchGains = SwitchGains()) -> float:
    """sigma(eps) as printed: 1/2 (1 - cos(2 atan(kc (y + ka y^3)))), y = kb + tan(eps pi / 2)."""
    eps = min(1.0, max(-1.0, eps))
    if abs(eps) >= 1.0:
        return 1.0
    y = g.kb + math.tan(0.5 * math.pi * eps)
    return 0.5 * (1.0 - math.cos(2.0 * math.atan(g.kc * (y + g.ka * y ** 3))))


def switch(sigma0: float, sigma1: float, floor: float = SwitchGains.switch_floor) -> float:
    """s of eq. (16): 1 when sigma0 = 1, 0 when sigma1 = 1 (regularized at the 0/0 corner)."""
    return (1.0 - sigma1 + floor) / (2.0 - sigma0 - sigma1 + 2.0 * floor)


def close_impact_blend(s: float, delta: float, min_gap: float) -> float:
    """s' of the close-impacts rule: s pulled toward 1/2 while delta < min_gap (C1 in delta)."""
    if min_gap <= 0.0 or delta >= min_gap:
        return s
    u = max(delta, 0.0) / min_gap
    return 0.5 + (s - 0.5) * u * u * (3.0 - 2.0 * u)


def time_to_nearest_impact(w: Array, z_c: float, gravity: float = GRAVITY) -> float:
    """d = (1 - |eps|) T / 2: time from the ball to its nearest impact, past or next (s)."""
    return 0.5 * (1.0 - abs(phase(w, z_c, gravity))) * flight_time(w, z_c, gravity)


def wrap_phase(e: float) -> float:
    """Wrap a phase (period 2 in eps units) into [-1, 1)."""
    return (e + 1.0) % 2.0 - 1.0


def predicted_phase_at_impact(
    w_i: Array, w_j: Array, z_c: float, gravity: float = GRAVITY
) -> float:
    """e_ij of (PR2): ball j's phase when ball i next reaches the paddle (0 in anti-phase)."""
    eps_i, eps_j = phase(w_i, z_c, gravity, clip=False), phase(w_j, z_c, gravity, clip=False)
    t_i, t_j = flight_time(w_i, z_c, gravity), flight_time(w_j, z_c, gravity)
    ratio = t_i / t_j if t_j > 1e-9 else 1.0
    return wrap_phase(eps_j + (1.0 - eps_i) * ratio)


@dataclass(frozen=True)
class PhaseRegulation:
    """(PR3): gain c (0 = off: the pure eqs. 15-16 law) and the largest relative energy trim."""

    gain: float = 1.0
    max_trim: float = 0.25

    def energy_factor(self, e_ij: float) -> float:
        """eta_bar_i / eta_nom_i for ball j's predicted phase e_ij at ball i's impact."""
        trim = -self.gain * math.sin(math.pi * e_ij) / math.pi
        return 1.0 + min(self.max_trim, max(-self.max_trim, trim))


def anti_phase_error(w_i: Array, w_j: Array, z_c: float, gravity: float = GRAVITY) -> float:
    """Phase difference from anti-phase in periods, in [-1/2, 1/2): e_ij / 2."""
    return 0.5 * predicted_phase_at_impact(w_i, w_j, z_c, gravity)


@dataclass
class TwoJuggleLaw:
    """m_II of eq. (15): two one-ball mirror laws (each its own set point: apex height and position,
    the points apart), one paddle. Both laws share the geometry, gravity and ball radius.

    ``position(w0, w1)`` and ``reference(w0, w1) -> (q, qd, qdd)`` along both balls' flights.
    ``regulation.gain = 0`` gives the pure eqs. 15-16 law.
    """

    laws: tuple[MirrorLaw, MirrorLaw]
    switch_gains: SwitchGains = field(default_factory=SwitchGains)
    regulation: PhaseRegulation = field(default_factory=PhaseRegulation)

    @classmethod
    def at(cls, apex_positions, apex_height: float = 0.62, gains: MirrorLawGains | None = None,
           geom: BuehglerGeometry | None = None, **kwargs) -> 'TwoJuggleLaw':
        """Both balls peaking at ``apex_height`` (equal flight times), at the two
        ``apex_positions``."""
        g = MirrorLawGains() if gains is None else gains
        laws = tuple(MirrorLaw(apex_height=apex_height, apex_position=tuple(p), gains=g, geom=geom)
                     for p in apex_positions)
        return cls(laws=laws, **kwargs)

    def __post_init__(self) -> None:
        law = self.laws[0]
        self.geom, self.gravity, self.ball_radius, self.gains = (
            law.geom,
            law.gravity,
            law.ball_radius,
            law.gains,
        )
        self.z_c = impact_height(self.geom, self.ball_radius)

    @property
    def apex_heights(self) -> tuple[float, float]:
        return tuple(law.apex_height for law in self.laws)

    @property
    def apex_positions(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return tuple(tuple(law.apex_position) for law in self.laws)

    def ball_law(self, i: int, w_i: Array, w_j: Array) -> Array:
        """m_i(w_i, w_j): ball i's mirror law with its energy set point trimmed by (PR3)."""
        law = self.laws[i]
        sp = law.set_point
        factor = self.regulation.energy_factor(
            predicted_phase_at_impact(w_i, w_j, self.z_c, self.gravity)
        )
        g_zc = self.gravity * self.z_c
        trimmed = replace(sp, eta_bar=g_zc + (sp.eta_bar - g_zc) * factor)
        return mirror_law_position(
            w_i, trimmed, self.gains, self.geom, self.ball_radius, self.gravity
        )

    def switch_value(self, w0: Array, w1: Array) -> float:
        """s of eq. (16), with the close-impacts rule (module docstring)."""
        g = self.switch_gains
        s = switch(urgency(phase(w0, self.z_c, self.gravity), g),
                   urgency(phase(w1, self.z_c, self.gravity), g), g.switch_floor)
        if g.min_gap <= 0.0:
            return s
        delta = (time_to_nearest_impact(w0, self.z_c, self.gravity)
                 + time_to_nearest_impact(w1, self.z_c, self.gravity))
        return close_impact_blend(s, delta, g.min_gap)

    def position(self, w0: Array, w1: Array) -> Array:
        """q = m_II(w0, w1), eq. (15)."""
        s = self.switch_value(w0, w1)
        q0 = self.ball_law(0, w0, w1)
        q1 = self.ball_law(1, w1, w0)
        # Blend angles through their difference, so a +-pi wrap of q1 does not blend to nonsense.
        return q1 + s * (np.remainder(q0 - q1 + math.pi, 2 * math.pi) - math.pi)

    def reference(
        self, w0: Array, w1: Array, h: float = DERIVATIVE_STEP
    ) -> tuple[Array, Array, Array]:
        """(q, qd, qdd) of q(t) = m_II(w0(t), w1(t)) along both ballistic flights."""
        w = np.concatenate([np.asarray(w0, float), np.asarray(w1, float)])
        return flow_derivatives(
            lambda x: self.position(x[:6], x[6:]), w, h, self.gravity, flow=_pair_flow
        )


def _pair_flow(w: Array, t: float | Array, gravity: float) -> Array:
    """Both balls' flights of a pair state (..., 12) by the intervals ``t`` (scalar or (K,))."""
    return np.concatenate([predict_ball(w[..., :6], t, gravity),
                           predict_ball(w[..., 6:], t, gravity)], axis=-1)


def blade_apex_positions(
    center: tuple[float, float], separation: float, geom: BuehglerGeometry | None = None
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Two apex points on the level paddle's blade line through ``center``, ``separation`` apart.

    The blade of a level paddle at q1 is the line Rz(q1) (-s2, d2): two balls on it are both over
    the paddle, so switching between them needs (almost) no turn of joint 1, only radial tilt.
    """
    g = default_datasheet().geometry if geom is None else geom
    x, y = center
    r2 = x * x + y * y
    s_c = math.sqrt(max(r2 - g.d2 ** 2, 0.0))
    q1 = math.atan2(y, x) - math.atan2(g.d2, -s_c)
    c, s = math.cos(q1), math.sin(q1)

    def point(s2: float) -> tuple[float, float]:
        return (c * -s2 - s * g.d2, s * -s2 + c * g.d2)
    return point(s_c - 0.5 * separation), point(s_c + 0.5 * separation)


__all__ = [
    'PhaseRegulation',
    'SwitchGains',
    'TwoJuggleLaw',
    'anti_phase_error',
    'blade_apex_positions',
    'close_impact_blend',
    'flight_time',
    'impact_height',
    'phase',
    'predicted_phase_at_impact',
    'relative_energy',
    'switch',
    'time_to_nearest_impact',
    'urgency',
    'wrap_phase',
]
