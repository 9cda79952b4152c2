"""When a predicted ball flight meets the striker: the impact time from the robot's joint states.

The stereo frames alone cannot say *when* an impact happened (test_impact_information.py), but
the robot can: its joint positions, through forward kinematics, give the striking face at every
control tick (Rizzi & Koditschek 1992, eqs. 4-5 for the Buehgler paddle; Nakashima et al. eq. 2
for the racket), and the pre-impact flight (eq. 2, well determined by the many pre-impact
frames) says when the ball centre comes within one ball radius of it. Eq. (3)'s jump is along
that face's normal n, which the contact also gives.

`JointHistory` keeps the last ~2 s of (time, q) in a ring buffer: storing a tick is one row
copy, so the 500 Hz observer pays nothing until a re-fit asks. `StrikerContact.first_contact`
then evaluates the kinematics only at the few ticks bisection needs (the ball approaches the
face monotonically over the ~50 ms a re-fit looks at), and linear interpolation between two
ticks 2 ms apart finds the crossing to a few microseconds (the relative acceleration's
contribution over a tick is ~|a| h^2 / 8 < 0.1 mm). Fixed surfaces (the wall) are solved in
closed form: the distance of a parabola from a plane is a quadratic in t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np

from juggler_interfaces.ballistics import GRAVITY

BALL_RADIUS = 0.02  # m (docs/architecture.md: ping-pong balls)
_G = np.array([0.0, 0.0, -GRAVITY])


class SurfaceLike(Protocol):
    """What `juggler_description.striker_surface.Surface` provides (a bounded plane)."""

    name: str
    point: np.ndarray
    normal: np.ndarray
    axes: np.ndarray
    half_size: tuple[float, float]


@dataclass(frozen=True)
class Contact:
    """Where and when the predicted flight touches a surface (ball centre one radius off it)."""

    time: float
    position: np.ndarray  # ball centre at contact (world, m)
    normal: np.ndarray  # the surface's unit normal there: eq. (3)'s jump axis
    surface: str  # 'paddle', 'racket', 'wall', ...
    closing_speed: float  # n . (surface velocity - ball velocity) > 0, m/s: how fast the gap closes
    # n . (velocity of the face at the contact point), m/s: eq. (3)'s n^T v, from the FK of the
    # two ticks around the touch (a fixed surface: 0)
    surface_speed: float = 0.0


class ContactFinder(Protocol):
    """What the ball filter asks at an impact re-fit (plain arguments, no ROS types)."""

    def first_contact(self, x: np.ndarray, t: float, lo: float, hi: float,
                      horizon: float = 0.0) -> Contact | None:
        ...


def _flight(x: np.ndarray, t0: float, t: float) -> np.ndarray:
    """Ball centre at t on the eq. (2) parabola through state x = [p; v] at t0."""
    s = t - t0
    return x[:3] + s * x[3:] + 0.5 * s * s * _G


class JointHistory:
    """The last `capacity` joint positions per control tick (times strictly increasing).

    A linear buffer of twice the capacity, compacted when full, so the history is always one
    contiguous, sorted slice: `span` is two binary searches and two slices, no reordering
    (it runs for every published ball state).
    """

    def __init__(self, dof: int, capacity: int = 1024) -> None:
        self.capacity = capacity
        self._t = np.full(2 * capacity, -math.inf)
        self._q = np.zeros((2 * capacity, dof))
        self._end = 0  # the history is rows [max(0, _end - capacity), _end)

    def __len__(self) -> int:
        return min(self._end, self.capacity)

    def append(self, t: float, q: Sequence[float]) -> None:
        if self._end and not t > self._t[self._end - 1]:
            return  # a repeated or older tick adds nothing (and would break the ordering)
        if self._end == len(self._t):  # full: move the newest capacity - 1 rows to the front
            keep = self.capacity - 1
            self._t[:keep] = self._t[self._end - keep:self._end]
            self._q[:keep] = self._q[self._end - keep:self._end]
            self._end = keep
        self._t[self._end] = t
        self._q[self._end] = q
        self._end += 1

    def _rows(self) -> tuple[np.ndarray, np.ndarray]:
        start = max(0, self._end - self.capacity)
        return self._t[start:self._end], self._q[start:self._end]

    def span(self, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
        """Ticks (times, q rows) from the last one at or before lo to the first at or after hi.

        Empty when the history does not reach back to lo; it ends at the newest tick when
        that is before hi (joint states and frames come on different topics, so the last
        ticks may still be on their way: a contact they would show is then not found).
        Views into the buffer: valid until the next `append`.
        """
        ts, qs = self._rows()
        if len(ts) < 2 or ts[0] > lo or ts[-1] <= lo:
            return ts[:0], qs[:0]
        a = int(np.searchsorted(ts, lo, side='right')) - 1
        b = int(np.searchsorted(ts, hi, side='left'))
        return ts[a : b + 1], qs[a : b + 1]

    def span_ahead(self, lo: float, hi: float, horizon: float) -> tuple[np.ndarray, np.ndarray]:
        """`span`, continued past the newest tick toward hi (at most `horizon` s) at the last
        two ticks' constant joint velocity, on their tick interval.

        For a prediction of where the striker will be: in lockstep the ball states for tick t are
        computed before the joint states of t exist (the observer is vision_delay behind). On a
        one_ball run, contacts predicted from joint states 17 ms old were 0.09 ms RMS off
        (0.20 at 25 ms) and the face's normal speed 3.0 cm/s (docs/results.md); a quadratic did
        better on the simulator but would amplify encoder noise by 1/h^2.
        """
        return self.ticks_ahead(lo, hi, horizon).arrays()

    def ticks_ahead(self, lo: float, hi: float, horizon: float) -> Ticks:
        """`span_ahead`'s ticks, each evaluated only when asked (a contact search reads a few)."""
        ts, qs = self.span(lo, hi)
        if horizon <= 0.0 or len(self) < 2 or (len(ts) and ts[-1] >= hi):
            return Ticks(ts, qs)
        t_new, q_new = float(self._t[self._end - 1]), self._q[self._end - 1]
        if len(ts) == 0:
            if not lo - horizon < t_new <= lo:
                # the history does not reach back to lo, or ends too long before
                return Ticks(ts, qs)
            ts, qs = np.array([t_new]), q_new[None]  # all of [lo, hi] is ahead
        h = t_new - float(self._t[self._end - 2])
        qd = (q_new - self._q[self._end - 2]) / h
        ahead = max(0, int(math.ceil(min(hi - t_new, horizon) / h)))
        return Ticks(ts, qs, ahead, t_new, q_new, h, qd)


@dataclass(frozen=True)
class Ticks:
    """Joint ticks: the history's rows ts, qs, then `ahead` extrapolated ones, the k-th (k = 1,
    2, ...) at t_new + k h with q_new + k h qd. `t`, `q` evaluate one tick, `arrays` all of them
    (the same numbers either way)."""

    ts: np.ndarray
    qs: np.ndarray
    ahead: int = 0
    t_new: float = 0.0
    q_new: np.ndarray | None = None
    h: float = 0.0
    qd: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.ts) + self.ahead

    def t(self, k: int) -> float:
        n = len(self.ts)
        return self.ts[k] if k < n else self.t_new + (k - n + 1) * self.h

    def q(self, k: int) -> np.ndarray:
        n = len(self.ts)
        return self.qs[k] if k < n else self.q_new + ((k - n + 1) * self.h) * self.qd

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        if self.q_new is None:
            return self.ts, self.qs
        steps = np.arange(1, self.ahead + 1) * self.h
        return (np.concatenate([self.ts, self.t_new + steps]),
                np.concatenate([self.qs, self.q_new + steps[:, None] * self.qd]))


class StrikerContact:
    """`ContactFinder` from the robot's joint history, its face kinematics and fixed planes.

    surface: joint positions -> the striking face (e.g. juggler_description.striker_surface).
    static: fixed surfaces (the wall x = l). edge_margin: how far (m) beyond the face's edge the
    ball centre may be and still count as a face contact (beyond it the ball meets the rim at
    another normal, or misses: the filter then falls back on vision alone).
    """

    def __init__(self, surface: Callable[[np.ndarray], SurfaceLike], dof: int,
                 static: Sequence[SurfaceLike] = (), ball_radius: float = BALL_RADIUS,
                 edge_margin: float = 0.0, capacity: int = 1024) -> None:
        self.surface = surface
        self.static = tuple(static)
        self.radius = ball_radius
        self.margin = edge_margin
        self.history = JointHistory(dof, capacity)
        # The face at a joint position, by its bytes: every published state's contact search
        # asks for the faces of about the same few ticks (the kinematics are a pure function).
        self._faces: dict[bytes, SurfaceLike] = {}

    def add_joint_state(self, t: float, q: Sequence[float]) -> None:
        self.history.append(t, q)

    def first_contact(self, x: np.ndarray, t: float, lo: float, hi: float,
                      horizon: float = 0.0) -> Contact | None:
        """Earliest contact in [lo, hi] of the flight through state x at time t, or None.

        horizon: how far (s) past the newest joint state the striker may be extrapolated
        (`JointHistory.span_ahead`); 0: only where the joint states reach.
        """
        found = [c for c in (self._striker_contact(x, t, lo, hi, horizon),
                             *(self._static_contact(s, x, t, lo, hi) for s in self.static)) if c]
        return min(found, key=lambda c: c.time) if found else None

    def _face(self, q: np.ndarray) -> SurfaceLike:
        key = q.tobytes()
        surf = self._faces.get(key)
        if surf is None:
            if len(self._faces) >= 256:
                self._faces.clear()
            surf = self._faces[key] = self.surface(q)
        return surf

    def _gap(self, surf: SurfaceLike, b: np.ndarray) -> float:
        """Signed distance of the ball's surface from the face plane (> 0: in front of it)."""
        return float(surf.normal @ (b - surf.point)) - self.radius

    def _on_face(self, surf: SurfaceLike, b: np.ndarray) -> bool:
        u = (b - surf.point) @ surf.axes
        return abs(float(u[0])) <= surf.half_size[0] + self.margin and \
            abs(float(u[1])) <= surf.half_size[1] + self.margin

    def _striker_contact(self, x: np.ndarray, t0: float, lo: float, hi: float,
                         horizon: float = 0.0) -> Contact | None:
        ticks = self.history.ticks_ahead(lo, hi, horizon)
        if len(ticks) < 2:
            return None
        cache: dict[int, tuple[SurfaceLike, float]] = {}

        def gap(k: int) -> float:
            if k not in cache:
                surf = self._face(ticks.q(k))
                cache[k] = (surf, self._gap(surf, _flight(x, t0, ticks.t(k))))
            return cache[k][1]

        a, b = 0, len(ticks) - 1
        if not (gap(a) > 0.0 and gap(b) <= 0.0):
            return (
                None  # in front of the face all along (no contact yet), or behind it from the start
            )
        while b - a > 1:  # bisection on the ticks: the gap closes monotonically over a re-fit
            m = (a + b) // 2
            a, b = (m, b) if gap(m) > 0.0 else (a, m)
        ga, gb = gap(a), gap(b)
        t_a, t_b = ticks.t(a), ticks.t(b)
        t_c = float(t_a + (t_b - t_a) * ga / (ga - gb))
        if not lo <= t_c <= hi:
            return None
        surf = cache[a][0] if t_c - t_a <= t_b - t_c else cache[b][0]
        pos = _flight(x, t0, t_c)
        if not self._on_face(surf, pos):
            return None
        # The face's own normal speed at the contact point: its plane's distance from the fixed
        # point pos over the tick (not the gap rate minus n . v_ball, which would mix the ball's
        # tick-mean velocity with its velocity at t_c: up to g h / 2 = 1 cm/s off).
        sa, sb = cache[a][0], cache[b][0]
        u_n = float(sa.normal @ (pos - sa.point) - sb.normal @ (pos - sb.point)) / float(
            t_b - t_a
        )
        return Contact(t_c, pos, np.asarray(surf.normal, dtype=float), surf.name,
                       float((ga - gb) / (t_b - t_a)), u_n)

    def _static_contact(self, surf: SurfaceLike, x: np.ndarray, t0: float, lo: float,
                        hi: float) -> Contact | None:
        # gap(s) = c0 + c1 s + c2 s^2 along the flight, s = t - t0: the first root where it closes
        n = surf.normal
        c0 = self._gap(surf, x[:3])
        c1 = float(n @ x[3:])
        c2 = 0.5 * float(n @ _G)
        roots = np.roots([c2, c1, c0]) if abs(c2) > 1e-12 else (np.array([-c0 / c1]) if c1 else [])
        for s in sorted(float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12):
            t_c = t0 + s
            if lo <= t_c <= hi and c1 + 2.0 * c2 * s < 0.0:  # closing, not separating
                pos = _flight(x, t0, t_c)
                if self._on_face(surf, pos):
                    return Contact(t_c, pos, np.asarray(n, dtype=float), surf.name,
                                   -(c1 + 2.0 * c2 * s))
        return None


__all__ = ['BALL_RADIUS', 'Contact', 'ContactFinder', 'JointHistory', 'StrikerContact', 'Ticks']
