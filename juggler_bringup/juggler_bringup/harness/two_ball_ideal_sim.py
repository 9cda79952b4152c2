"""Two balls and one ideal paddle under the two-juggle law, eq. (15): pure numpy, for tests and
studies.

The paddle follows q(t) = m_II(w0(t), w1(t)) exactly (perfect tracking; the one-ball mirror law of
the ball left when the other is lost). Each ball flies by eq. (2) and bounces by eq. (3) when its
centre reaches the paddle plane lifted by one ball radius (n . (b - p) = r_ball) while falling and
over the paddle; a ball that crosses the plane off the paddle, or falls below ``floor_z``, is
lost. Balls do not touch each other here (their apex points are apart).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from juggler_control.impact_model import impact_velocity, predict_ball
from juggler_control.mirror_law import DEFAULT_ALPHA
from juggler_control.two_juggle import TwoJuggleLaw
from juggler_description.buehgler_kinematics import (
    paddle_normal,
    point_jacobian,
    rotation,
    shoulder_origin,
)
from juggler_interfaces.ballistics import GRAVITY, apex_height

Array = np.ndarray

#: Scan step (s): a ball falls < 2 cm per step, the paddle moves far less.
_STEP = 2e-3


@dataclass(frozen=True)
class BallImpact:
    ball: int
    t: float
    w_before: Array
    w_after: Array
    s2: float


@dataclass
class TwoBallRun:
    impacts: list[BallImpact] = field(default_factory=list)
    lost: dict[int, tuple[float, str]] = field(default_factory=dict)  # ball -> (time, why)

    def impact_times(self, ball: int) -> Array:
        return np.array([imp.t for imp in self.impacts if imp.ball == ball])

    def apex_heights(self, ball: int, gravity: float = GRAVITY) -> Array:
        """Apex height of the flight after each impact of ``ball``."""
        return np.array([apex_height(imp.w_after[2], imp.w_after[5], gravity)
                         for imp in self.impacts if imp.ball == ball])

    def anti_phase_errors(self) -> Array:
        """At each impact after the first two: (gap since the other ball's impact) / T - 1/2.

        T = the sum of the last two gaps (one period when the impacts alternate); an impact that
        follows one of the same ball (the pattern broke) counts as an error of -1/2.
        """
        out = []
        imps = self.impacts
        for k in range(2, len(imps)):
            a, b, c = imps[k - 2], imps[k - 1], imps[k]
            if c.ball == b.ball:
                out.append(-0.5)
                continue
            out.append((c.t - b.t) / (c.t - a.t) - 0.5)
        return np.array(out)


class TwoBallIdealSim:
    """Event loop of the two-juggle with an ideal paddle."""

    def __init__(
        self, law: TwoJuggleLaw, alpha: float = DEFAULT_ALPHA, floor_z: float = 0.0
    ) -> None:
        self.law, self.alpha, self.floor_z = law, alpha, floor_z
        self.g = law.gravity
        self.geom = law.geom

    def _states(self, balls: dict[int, tuple[float, Array]], t: float) -> dict[int, Array]:
        return {i: predict_ball(w, t - t0, self.g) for i, (t0, w) in balls.items()}

    def _q(self, ws: dict[int, Array]) -> Array:
        if len(ws) == 2:
            return self.law.position(ws[0], ws[1])
        (i, w), = ws.items()
        return self.law.laws[i].position(w)

    def _reference(self, ws: dict[int, Array]) -> tuple[Array, Array]:
        if len(ws) == 2:
            q, qd, _ = self.law.reference(ws[0], ws[1])
        else:
            (i, w), = ws.items()
            q, qd, _ = self.law.laws[i].reference(w)
        return q, qd

    def _distance(self, q: Array, w: Array) -> float:
        n = paddle_normal(q)
        return (
            float(n @ (w[:3] - shoulder_origin(q, self.geom))) - self.geom.dg - self.law.ball_radius
        )

    def _distances(self, balls, t: float) -> dict[int, float]:
        ws = self._states(balls, t)
        q = self._q(ws)
        return {i: self._distance(q, w) for i, w in ws.items()}

    def run(self, balls: dict[int, Array], duration: float, t0: float = 0.0,
            releases: list[tuple[float, int, Array]] = ()) -> TwoBallRun:
        """Run from states ``balls`` (id 0/1 -> w at t0) for ``duration`` s.

        releases: (time, id, w) -- a ball put into flight at that time (the second ball's release).
        """
        live: dict[int, tuple[float, Array]] = {
            i: (t0, np.asarray(w, float)) for i, w in balls.items()
        }
        pending = sorted(releases, key=lambda r: r[0])
        out = TwoBallRun()
        t = t0
        d_prev = self._distances(live, t) if live else {}
        while t < t0 + duration and (live or pending):
            t_next = t + _STEP
            if pending and pending[0][0] <= t_next:
                t_rel, i, w = pending.pop(0)
                # fly the others to the release instant first, then add the new ball
                t_next = max(t_rel, t + 1e-9)
                live = {k: (t_next, w_k) for k, w_k in self._states(live, t_next).items()}
                live[i] = (t_next, np.asarray(w, float))
                t, d_prev = t_next, self._distances(live, t_next)
                continue
            d = self._distances(live, t_next) if live else {}
            ws = self._states(live, t_next)
            hit = [i for i in live if d_prev.get(i, 1.0) > 0.0 >= d[i] and ws[i][5] < 0.0]
            if hit:
                i = min(hit, key=lambda k: self._crossing(live, k, t, t_next))
                t_imp = self._crossing(live, i, t, t_next)
                self._impact(live, i, t_imp, out)
                t = t_imp + 1e-9
                d_prev = self._distances(live, t) if live else {}
                continue
            for i, w in ws.items():
                if w[2] < self.floor_z:
                    out.lost[i] = (t_next, 'fell below the floor')
            for i in [i for i in live if i in out.lost]:
                del live[i]
            t, d_prev = t_next, ({i: d[i] for i in live} if live else {})
        return out

    def _crossing(self, live, i: int, t_lo: float, t_hi: float) -> float:
        for _ in range(60):
            t_mid = 0.5 * (t_lo + t_hi)
            if self._distances(live, t_mid)[i] > 0.0:
                t_lo = t_mid
            else:
                t_hi = t_mid
            if t_hi - t_lo < 1e-11:
                break
        return t_hi

    def _impact(self, live, i: int, t_imp: float, out: TwoBallRun) -> None:
        ws = self._states(live, t_imp)
        q, qd = self._reference(ws)
        n = paddle_normal(q)
        w = ws[i]
        contact = w[:3] - self.law.ball_radius * n
        rel = rotation(q).T @ (contact - shoulder_origin(q, self.geom))
        s1, s2 = float(rel[1]), float(rel[2])
        for k, w_k in ws.items():
            live[k] = (t_imp, w_k)
        if not (
            self.geom.paddle_s2_min <= s2 <= self.geom.paddle_s2_max
            and abs(s1) <= 0.5 * self.geom.paddle_width
        ):
            out.lost[i] = (
                t_imp,
                f"crossed the paddle plane off the paddle (s1={s1:.3f}, s2={s2:.3f} m)",
            )
            del live[i]
            return
        v = point_jacobian(q, contact, self.geom) @ qd
        w_after = np.concatenate([w[:3], impact_velocity(w[3:], v, n, self.alpha)])
        live[i] = (t_imp, w_after)
        out.impacts.append(BallImpact(i, t_imp, w, w_after, s2))


def release_state(law: TwoJuggleLaw, ball: int) -> Array:
    """Ball ``ball`` at rest at its apex set point (how the second ball is released)."""
    x, y = law.apex_positions[ball]
    return np.array([x, y, law.apex_heights[ball], 0.0, 0.0, 0.0])


def released_pair_run(law: TwoJuggleLaw, release_phase_difference: float, duration: float,
                      alpha: float = DEFAULT_ALPHA) -> TwoBallRun:
    """Ball 0 juggled at its fixed point; ball 1 released at rest at its apex so that the phase
    difference of the pair at release is ``release_phase_difference`` (periods; 0.5 = anti-phase:
    ball 1 at its apex when ball 0 is struck; 0 = in phase: both at their apexes together).
    """
    w0 = release_state(law, 0)  # ball 0 at its apex at t = 0, struck at T/2
    T = 2.0 * np.sqrt(2.0 * (law.apex_heights[0] - law.z_c) / law.gravity)
    t_rel = (release_phase_difference % 1.0) * T  # ball 1 at its apex this long after ball 0's apex
    return TwoBallIdealSim(law, alpha).run(
        {0: w0}, duration, releases=[(t_rel, 1, release_state(law, 1))]
    )


__all__ = ['BallImpact', 'TwoBallIdealSim', 'TwoBallRun', 'release_state', 'released_pair_run']
