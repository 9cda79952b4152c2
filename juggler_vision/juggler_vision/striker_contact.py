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

The published states of one frame's burst of control ticks ask for the same flight's contact
with only the end of the interval changing: `ContactSearch` keeps the gaps, the crossings and
the fixed planes' roots of one (flight, lo, horizon) for every hi, and `StrikerContact` keeps
the searches it made until the next joint state, so a tick's state costs its own few ticks of
kinematics instead of a whole search; each answer has the numbers of a search of its own.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np

from juggler_interfaces.ballistics import GRAVITY

BALL_RADIUS = 0.02  # m (docs/architecture.md: ping-pong balls)
_G = np.array([0.0, 0.0, -GRAVITY])
_GZ = -GRAVITY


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
    # In floats, element by element in numpy's order (x[:3] + s x[3:] + (s^2 / 2) g): the same
    # numbers at a fraction of four small-array operations (a burst evaluates it per tick).
    p0, p1, p2, v0, v1, v2 = x.tolist()
    s = float(t) - float(t0)
    h = 0.5 * s * s
    return np.array([p0 + s * v0 + h * 0.0, p1 + s * v1 + h * 0.0, p2 + s * v2 + h * _GZ])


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
        self.version = 0  # counts the appends: what was read from the buffer is stale after one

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
        self.version += 1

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
        ticks = self.ticks_from(lo, horizon)
        return ticks.arrays(ticks.count(hi))

    def ticks_from(self, lo: float, horizon: float) -> Ticks:
        """The ticks `span_ahead(lo, hi, horizon)` reads, for every hi at once: the first
        `Ticks.count(hi)` of them are its ticks (the same numbers), each evaluated only when asked
        (a contact search reads a few). Valid until the next `append`."""
        ts, qs = self._rows()
        anchored = False  # the ticks start at the newest one (all of [lo, hi] is ahead)
        if len(ts) < 2 or ts[0] > lo or ts[-1] <= lo:
            if horizon <= 0.0 or len(ts) < 2 or not lo - horizon < ts[-1] <= lo:
                # the history does not reach back to lo, or ends too long before
                return Ticks(ts[:0], qs[:0])
            ts, qs, anchored = ts[-1:], qs[-1:], True
        else:
            a = int(np.searchsorted(ts, lo, side='right')) - 1
            ts, qs = ts[a:], qs[a:]
        if horizon <= 0.0:
            return Ticks(ts, qs)
        t_new, q_new = float(self._t[self._end - 1]), self._q[self._end - 1]
        h = t_new - float(self._t[self._end - 2])
        qd = (q_new - self._q[self._end - 2]) / h
        return Ticks(ts, qs, horizon, anchored, t_new, q_new, h, qd)


@dataclass(frozen=True)
class Ticks:
    """Joint ticks: the history's rows ts, qs, then (horizon > 0) extrapolated ones, the k-th
    (k = 1, 2, ...) at t_new + k h with q_new + k h qd. `count(hi)` says how many of them reach
    hi; `t`, `q` evaluate one tick, `arrays` the first n (the same numbers either way)."""

    ts: np.ndarray
    qs: np.ndarray
    horizon: float = 0.0  # how far past t_new the extrapolated ticks may reach toward hi
    anchored: bool = False  # ts is the newest tick alone, before lo (every other tick ahead)
    t_new: float = 0.0
    q_new: np.ndarray | None = None
    h: float = 0.0
    qd: np.ndarray | None = None

    def __post_init__(self) -> None:
        # the times as floats, for count's search (bisect on a short list beats a numpy call)
        object.__setattr__(self, '_times', self.ts.tolist())

    def count(self, hi: float) -> int:
        """The ticks up to the first at or after hi (or the last `horizon` allows)."""
        n = len(self.ts)
        if not self.anchored:
            b = bisect.bisect_left(self._times, hi)  # np.searchsorted(ts, hi, side='left')
            if b < n or self.q_new is None:
                return min(b + 1, n)
        return n + max(0, int(math.ceil(min(hi - self.t_new, self.horizon) / self.h)))

    def t(self, k: int) -> float:
        n = len(self.ts)
        return self.ts[k] if k < n else self.t_new + (k - n + 1) * self.h

    def q(self, k: int) -> np.ndarray:
        n = len(self.ts)
        return self.qs[k] if k < n else self.q_new + ((k - n + 1) * self.h) * self.qd

    def arrays(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.ts)
        if count <= n:
            return self.ts[:count], self.qs[:count]
        steps = np.arange(1, count - n + 1) * self.h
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
        # The searches made since the last joint state, by (flight, t, lo, horizon): the states
        # of one burst of ticks ask for the same flight's contact with only hi changing.
        self._searches: dict[tuple, ContactSearch] = {}
        self._searches_version = -1

    def add_joint_state(self, t: float, q: Sequence[float]) -> None:
        self.history.append(t, q)

    def first_contact(self, x: np.ndarray, t: float, lo: float, hi: float,
                      horizon: float = 0.0) -> Contact | None:
        """Earliest contact in [lo, hi] of the flight through state x at time t, or None.

        horizon: how far (s) past the newest joint state the striker may be extrapolated
        (`JointHistory.span_ahead`); 0: only where the joint states reach.
        """
        return self.contact_search(x, t, lo, horizon).first(hi)

    def contact_search(self, x: np.ndarray, t: float, lo: float,
                       horizon: float = 0.0) -> ContactSearch:
        """`first_contact(x, t, lo, hi, horizon)` for any number of hi (`ContactSearch.first`),
        until the next `add_joint_state` (the same search again when asked again before it)."""
        if self._searches_version != self.history.version:
            self._searches.clear()
            self._searches_version = self.history.version
        x = np.array(x, dtype=float)  # a copy: the caller may change its state in place
        key = (x.tobytes(), float(t), float(lo), float(horizon))
        search = self._searches.get(key)
        if search is None:
            if len(self._searches) >= 64:
                self._searches.clear()
            search = self._searches[key] = ContactSearch(self, x, t, lo, horizon)
        return search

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

    def _static_contact(self, surf: SurfaceLike, x: np.ndarray, t0: float,
                        lo: float) -> Contact | None:
        """The first contact with the fixed plane surf at or after lo (any hi: the roots come in
        time order, so the first one before hi is this one if it is before hi)."""
        # gap(s) = c0 + c1 s + c2 s^2 along the flight, s = t - t0: the first root where it closes
        n = surf.normal
        c0 = self._gap(surf, x[:3])
        c1 = float(n @ x[3:])
        c2 = 0.5 * float(n @ _G)
        roots = np.roots([c2, c1, c0]) if abs(c2) > 1e-12 else (np.array([-c0 / c1]) if c1 else [])
        for s in sorted(float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12):
            t_c = t0 + s
            if lo <= t_c and c1 + 2.0 * c2 * s < 0.0:  # closing, not separating
                pos = _flight(x, t0, t_c)
                if self._on_face(surf, pos):
                    return Contact(t_c, pos, np.asarray(n, dtype=float), surf.name,
                                   -(c1 + 2.0 * c2 * s))
        return None


class ContactSearch:
    """`StrikerContact.first_contact` of one flight (state x at t0) from one lo, for any hi.

    A burst of published states asks for the contact of the same flight before each of its
    ticks (only hi differs): the striker's gap at each joint tick, each bracketing pair's
    contact and the fixed planes' roots are computed once here, and each hi repeats
    first_contact's bisection over its own ticks (`Ticks.count`) on them, so every answer has
    the very numbers of a search of its own. The bisection on the ticks assumes the gap closes
    monotonically over the span (the ball approaches the face over the ~50 ms a re-fit or a
    burst looks at).
    """

    def __init__(self, finder: StrikerContact, x: np.ndarray, t0: float, lo: float,
                 horizon: float) -> None:
        self._finder, self._x, self._t0, self._lo = finder, x, t0, lo
        self._ticks = finder.history.ticks_from(lo, horizon)
        self._gaps: dict[int, tuple[SurfaceLike, float]] = {}
        self._brackets: dict[int, Contact | None] = {}  # by the bracket's first tick
        self._static = [c for c in (finder._static_contact(s, x, t0, lo) for s in finder.static)
                        if c is not None]

    def first(self, hi: float) -> Contact | None:
        """Earliest contact in [lo, hi], or None."""
        if hi < self._lo:
            return None
        found = [c for c in (self._striker(hi), *self._static) if c is not None and c.time <= hi]
        return min(found, key=lambda c: c.time) if found else None

    def _gap(self, k: int) -> float:
        g = self._gaps.get(k)
        if g is None:
            f, ticks = self._finder, self._ticks
            surf = f._face(ticks.q(k))
            g = self._gaps[k] = (surf, f._gap(surf, _flight(self._x, self._t0, ticks.t(k))))
        return g[1]

    def _striker(self, hi: float) -> Contact | None:
        b = self._ticks.count(hi) - 1
        if b < 1:
            return None
        gap, a = self._gap, 0
        if not (gap(a) > 0.0 and gap(b) <= 0.0):
            return (
                None  # in front of the face all along (no contact yet), or behind it from the start
            )
        while b - a > 1:  # bisection on the ticks: the gap closes monotonically over a re-fit
            m = (a + b) // 2
            a, b = (m, b) if gap(m) > 0.0 else (a, m)
        if a not in self._brackets:
            self._brackets[a] = self._crossing(a, b)
        return self._brackets[a]

    def _crossing(self, a: int, b: int) -> Contact | None:
        """The contact between ticks a and b = a + 1 (gap(a) > 0 >= gap(b)), if at or after lo
        and on the face."""
        f, ticks = self._finder, self._ticks
        (sa, ga), (sb, gb) = self._gaps[a], self._gaps[b]
        t_a, t_b = ticks.t(a), ticks.t(b)
        t_c = float(t_a + (t_b - t_a) * ga / (ga - gb))
        if not self._lo <= t_c:
            return None
        surf = sa if t_c - t_a <= t_b - t_c else sb
        pos = _flight(self._x, self._t0, t_c)
        if not f._on_face(surf, pos):
            return None
        # The face's own normal speed at the contact point: its plane's distance from the fixed
        # point pos over the tick (not the gap rate minus n . v_ball, which would mix the ball's
        # tick-mean velocity with its velocity at t_c: up to g h / 2 = 1 cm/s off).
        u_n = float(sa.normal @ (pos - sa.point) - sb.normal @ (pos - sb.point)) / float(
            t_b - t_a
        )
        return Contact(t_c, pos, np.asarray(surf.normal, dtype=float), surf.name,
                       float((ga - gb) / (t_b - t_a)), u_n)


__all__ = ['BALL_RADIUS', 'Contact', 'ContactFinder', 'ContactSearch', 'JointHistory',
           'StrikerContact', 'Ticks']
