"""Analyse a juggling run from its bag: impacts, drops, apexes, return map, observer error.

Core module (no rclpy). Reads with ``rosbags.highlevel.AnyReader``, which registers our
``juggler_msgs`` types from the ``ros2msg`` schemas stored in the MCAP, so a bag can be
analysed where juggler_msgs is not installed. Times are the messages' ``header.stamp``
(sim time), not receive times.

Inputs: ``/sim/ball_truth`` (BallStateArray, ground truth), ``/sim/impacts`` (ImpactEvent),
``/ball/states`` (BallStateArray, observer estimate; optional).

Wall juggling (a ball with wall impacts): :class:`WallAnalysis` per ball -- racket hits, wall hits
(a racket hit whose flight met the wall, ``juggler_control.wall_metrics``), the longest run of
them without a drop, the ball-centre hit point of each (contact point + r n) against the target
(x_bd, y_bd) and the apex of each wall flight against the height set point.

Example::

    run = analyze_bag('runs/run1', apex_set_point=(0.0, 0.0, 0.6))
    print(run.to_json())
    write_plots(run, 'runs/run1/plots')     # juggler_bringup.bag_plots
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from juggler_interfaces.ballistics import GRAVITY
from rosbags.highlevel import AnyReader

from .bag_metadata import METADATA_FILE, load_metadata

__all__ = [
    'APEX_SET_POINT_KEY',
    'GRAVITY',
    'Apex',
    'ApexStats',
    'BallAnalysis',
    'KickOutcome',
    'Impact',
    'ObserverError',
    'RunAnalysis',
    'WallAnalysis',
    'WallHit',
    'analyze_bag',
    'apex_errors',
    'apex_levels',
    'apex_stats',
    'count_drops',
    'distinct_levels',
    'flights_after',
    'format_wall',
    'kick_outcome',
    'orbit_period',
    'parse_set_point',
    'parse_wall_target',
    'read_joint_states',
    'settling_index',
    'struck_apexes',
    'wall_analysis',
]

APEX_SET_POINT_KEY = 'apex_set_point'
"""custom_data key of the apex set point: ``"x,y,z"`` (m) or a JSON list."""
STRIKERS = frozenset({'paddle', 'racket'})
TRUTH_TOPIC, IMPACTS_TOPIC, STATES_TOPIC = '/sim/ball_truth', '/sim/impacts', '/ball/states'
STATUS_LOST = 2
WALL_TARGET_KEY = 'wall_target'
"""custom_data key of the wall law's hit-point target: ``"x_bd,y_bd"`` (m)."""
PAPER_WALL_TARGET = (0.65, -0.25)
"""(x_bd, y_bd) of the wall-juggling paper (sec. 5): the target when the bag does not name one."""
BALL_RADIUS = 0.02
#: wall hits left out of the hit-point and apex statistics (the wall phase converging)
WALL_SKIP = 5


@dataclass(frozen=True)
class Impact:
    """One contact of a ball (from /sim/impacts)."""

    t: float
    ball_id: int
    body: str
    position: tuple[float, float, float]
    velocity_before: tuple[float, float, float]
    velocity_after: tuple[float, float, float]
    #: unit contact normal from the body toward the ball
    normal: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Apex:
    """Highest point of one flight; ``after_body`` is what started the flight (None: spawn)."""

    t: float
    position: tuple[float, float, float]
    after_body: str | None


@dataclass
class BallAnalysis:
    """Per-ball results. Apex statistics use the flights started by the paddle/racket."""

    ball_id: int
    strikes: int = 0
    drops: int = 0
    wall_hits: int = 0
    longest_run: int = 0
    impacts: list[Impact] = field(default_factory=list)
    apexes: list[Apex] = field(default_factory=list)
    apex_height_mean: float | None = None
    apex_height_std: float | None = None
    apex_height_rms_error: float | None = None
    apex_horizontal_mean: tuple[float, float] | None = None
    apex_horizontal_rms_error: float | None = None
    hit_points: list[tuple[float, float, float]] = field(default_factory=list)
    return_map: list[tuple[float, float]] = field(default_factory=list)
    #: wall juggling scores (None: the ball never met the wall)
    wall: WallAnalysis | None = None


@dataclass(frozen=True)
class WallHit:
    """A racket hit that ended a wall flight: ball centre there (contact point + r n, m), the
    apex of the flight it ended (highest ball-centre z since the racket hit before; None if the
    truth does not cover it) and its place in the current run without a drop (1, 2, ...)."""

    t: float
    position: tuple[float, float, float]
    apex: float | None
    run_index: int


@dataclass
class WallAnalysis:
    """Wall-juggling scores of one ball from the ground truth (the paper's sec. 5 figures).

    Errors are hit point minus target (x, y), over the wall hits after the first ``skip``;
    apex errors against ``apex_set_point`` (the height loop's set point), over the same hits.
    """

    target: tuple[float, float]
    apex_set_point: float | None
    skip: int
    racket_hits: int = 0
    wall_hits: int = 0
    consecutive_wall_hits: int = 0
    drops: int = 0
    hits: list[WallHit] = field(default_factory=list)
    hit_error_mean: tuple[float, float] | None = None
    hit_error_rms: tuple[float, float] | None = None
    hit_error_max: tuple[float, float] | None = None
    apex_mean: float | None = None
    apex_std: float | None = None
    apex_rms_error: float | None = None


@dataclass
class ObserverError:
    """Observer track vs the truth ball it follows, truth interpolated at the estimate stamps."""

    track_id: int
    truth_id: int
    samples: int
    position_rms: float
    velocity_rms: float
    position_max: float
    #: RMS errors over the states predicted from frames of the current flight only: no impact
    #: between the third frame before the last one used and the state time (the issue's
    #: "in-flight" errors; around an impact the estimate necessarily lags the camera), and none
    #: within IMPACT_GUARD after it (the observer turns a state at the touch it predicts, the
    #: simulator's velocity 0..1 ms later: a state that close describes the contact).
    in_flight_samples: int = 0
    in_flight_position_rms: float | None = None
    in_flight_velocity_rms: float | None = None
    #: after each striker/wall impact: RMS over impacts of the velocity error of the first state
    #: that used k frames exposed after the impact, for k = 1, 2, ... (index k - 1).
    post_impact_velocity_rms: list[float] = field(default_factory=list)
    post_impact_velocity_max: list[float] = field(default_factory=list)
    impacts_evaluated: int = 0


@dataclass
class RunAnalysis:
    """Everything :func:`analyze_bag` found; ``series`` holds the arrays the plots need."""

    bag: str
    t_start: float
    t_end: float
    apex_set_point: tuple[float, float, float] | None
    balls: dict[int, BallAnalysis]
    observer: list[ObserverError]
    series: dict[str, Any] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out.pop('series')
        out['balls'] = {str(k): v for k, v in out['balls'].items()}
        return out

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)


# -- reading ---------------------------------------------------------------------------------
def _stamp(header: Any) -> float:
    """Seconds of a header's stamp (or of a BallState's last_measurement)."""
    stamp = header.stamp if hasattr(header, 'stamp') else header.last_measurement
    return stamp.sec + stamp.nanosec * 1e-9


def _xyz(v: Any) -> tuple[float, float, float]:
    return (float(v.x), float(v.y), float(v.z))


@dataclass
class _Track:
    t: list[float] = field(default_factory=list)
    p: list[tuple[float, float, float]] = field(default_factory=list)
    v: list[tuple[float, float, float]] = field(default_factory=list)
    last_measurement: list[float] = field(default_factory=list)   # observer states only

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        order = np.argsort(np.asarray(self.t), kind='stable')
        return (np.asarray(self.t)[order], np.asarray(self.p).reshape(-1, 3)[order],
                np.asarray(self.v).reshape(-1, 3)[order])

    def last_measurement_array(self) -> np.ndarray:
        order = np.argsort(np.asarray(self.t), kind='stable')
        return np.asarray(self.last_measurement)[order]


def _read(bag: Path) -> tuple[dict[int, _Track], list[Impact], dict[int, _Track], dict[str, str]]:
    truth: dict[int, _Track] = defaultdict(_Track)
    states: dict[int, _Track] = defaultdict(_Track)
    impacts: list[Impact] = []
    with AnyReader([bag]) as reader:
        topics = {c.topic for c in reader.connections}
        if TRUTH_TOPIC not in topics:
            raise ValueError(f'{bag} has no {TRUTH_TOPIC}; analysis needs the simulator '
                             f'ground truth (topics in the bag: {sorted(topics)})')
        wanted = [c for c in reader.connections
                  if c.topic in (TRUTH_TOPIC, IMPACTS_TOPIC, STATES_TOPIC)]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == IMPACTS_TOPIC:
                impacts.append(Impact(_stamp(msg.header), int(msg.ball_id), str(msg.body),
                                      _xyz(msg.position), _xyz(msg.ball_velocity_before),
                                      _xyz(msg.ball_velocity_after), _xyz(msg.normal)))
                continue
            target = truth if conn.topic == TRUTH_TOPIC else states
            t = _stamp(msg.header)
            for ball in msg.balls:
                if conn.topic == STATES_TOPIC and ball.status == STATUS_LOST:
                    continue
                track = target[int(ball.id)]
                track.t.append(t)
                track.p.append(_xyz(ball.position))
                track.v.append(_xyz(ball.velocity))
                if conn.topic == STATES_TOPIC:
                    track.last_measurement.append(_stamp(ball))
    impacts.sort(key=lambda i: i.t)
    custom = load_metadata(bag).custom_data if (bag / METADATA_FILE).is_file() else {}
    return truth, impacts, states, custom


JOINT_STATES_TOPIC = '/joint_states'


def read_joint_states(bag: str | Path, t0: float = -math.inf, t1: float = math.inf
                      ) -> tuple[np.ndarray, tuple[str, ...], np.ndarray]:
    """(t, joint names, q (n, joints)) of ``/joint_states`` stamped in [t0, t1] (sim time).

    Reads only the messages logged near the window (the recorder logs at sim time), so a
    window of a long bag is cheap. Empty arrays when the bag has no joint states.
    """
    times: list[float] = []
    rows: list[list[float]] = []
    names: tuple[str, ...] = ()
    margin = 1.0
    start = None if math.isinf(t0) else max(0, int((t0 - margin) * 1e9))
    stop = None if math.isinf(t1) else int((t1 + margin) * 1e9)
    with AnyReader([Path(bag)]) as reader:
        wanted = [c for c in reader.connections if c.topic == JOINT_STATES_TOPIC]
        if wanted:
            for conn, _, raw in reader.messages(connections=wanted, start=start, stop=stop):
                msg = reader.deserialize(raw, conn.msgtype)
                t = _stamp(msg.header)
                if t0 <= t <= t1:
                    names = names or tuple(str(n) for n in msg.name)
                    times.append(t)
                    rows.append([float(x) for x in msg.position])
    order = np.argsort(np.asarray(times), kind='stable')
    q = np.asarray(rows, dtype=float).reshape(len(rows), -1)
    return np.asarray(times)[order], names, q[order]


def parse_set_point(value: str | Sequence[float] | None) -> tuple[float, float, float] | None:
    """``(x, y, z)`` from ``"x,y,z"``, a JSON list or a sequence; a lone number is a height."""
    if value is None or value == '':
        return None
    if isinstance(value, str):
        text = value.strip()
        items = json.loads(text) if text.startswith('[') else text.split(',')
    else:
        items = list(value)
    numbers = [float(x) for x in items]
    if len(numbers) == 1:
        return (math.nan, math.nan, numbers[0])
    if len(numbers) != 3:
        raise ValueError(f'apex set point {value!r}: expected x,y,z (or a single height)')
    return (numbers[0], numbers[1], numbers[2])


# -- per ball --------------------------------------------------------------------------------
def _apexes(t: np.ndarray, p: np.ndarray, v: np.ndarray, impacts: list[Impact]) -> list[Apex]:
    """Apex of each flight (between consecutive impacts) that rises and falls inside it."""
    bounds = [(-math.inf, None)] + [(i.t, i.body) for i in impacts] + [(math.inf, None)]
    apexes = []
    for (t0, body), (t1, _) in zip(bounds[:-1], bounds[1:]):
        inside = np.flatnonzero((t > t0) & (t < t1))
        if inside.size < 3:
            continue
        k = inside[np.argmax(p[inside, 2])]
        if k in (inside[0], inside[-1]):
            continue  # still rising or already falling at the ends: no apex in this flight
        # Ballistic refinement from the highest sample (exact for drag-free flight).
        vz = v[k, 2]
        dt = vz / GRAVITY
        position = (p[k, 0] + v[k, 0] * dt, p[k, 1] + v[k, 1] * dt,
                    p[k, 2] + vz * dt - 0.5 * GRAVITY * dt * dt)
        apexes.append(Apex(float(t[k] + dt), tuple(float(x) for x in position), body))
    return apexes


def _longest_run(impacts: list[Impact]) -> int:
    best = run = 0
    for impact in impacts:
        if impact.body in STRIKERS:
            run += 1
            best = max(best, run)
        elif impact.body == 'floor':
            run = 0
    return best


def _analyse_ball(ball_id: int, track: _Track | None, impacts: list[Impact],
                  set_point: tuple[float, float, float] | None,
                  wall_target: Sequence[float] = PAPER_WALL_TARGET) -> BallAnalysis:
    result = BallAnalysis(ball_id=ball_id, impacts=impacts)
    result.strikes = sum(i.body in STRIKERS for i in impacts)
    result.drops = sum(i.body == 'floor' for i in impacts)
    result.wall_hits = sum(i.body == 'wall' for i in impacts)
    result.longest_run = _longest_run(impacts)
    result.hit_points = [i.position for i in impacts if i.body in STRIKERS]
    if result.wall_hits:
        result.wall = wall_analysis(impacts, track.arrays() if track and track.t else None,
                                    wall_target, set_point[2] if set_point else None)
    if track is None or not track.t:
        return result
    result.apexes = _apexes(*track.arrays(), impacts)
    struck = [a for a in result.apexes if a.after_body in STRIKERS]
    if not struck:
        return result
    pos = np.array([a.position for a in struck])
    result.apex_height_mean = float(pos[:, 2].mean())
    result.apex_height_std = float(pos[:, 2].std())
    result.apex_horizontal_mean = (float(pos[:, 0].mean()), float(pos[:, 1].mean()))
    # Return map: consecutive flights, both started by the striker (a drop breaks the map).
    result.return_map = [
        (a.position[2], b.position[2]) for a, b in zip(result.apexes[:-1], result.apexes[1:])
        if a.after_body in STRIKERS and b.after_body in STRIKERS]
    if set_point is not None:
        result.apex_height_rms_error = float(np.sqrt(np.mean((pos[:, 2] - set_point[2]) ** 2)))
        if not math.isnan(set_point[0]):
            d2 = (pos[:, 0] - set_point[0]) ** 2 + (pos[:, 1] - set_point[1]) ** 2
            result.apex_horizontal_rms_error = float(np.sqrt(np.mean(d2)))
    return result


# -- wall juggling ---------------------------------------------------------------------------
def _flight_apex(t: np.ndarray, p: np.ndarray, v: np.ndarray, t0: float, t1: float
                 ) -> float | None:
    """Highest ball-centre z in (t0, t1), refined ballistically (the wall leaves v_z alone)."""
    i0, i1 = np.searchsorted(t, t0, side='right'), np.searchsorted(t, t1, side='left')
    if i1 - i0 < 3:
        return None
    k = i0 + int(np.argmax(p[i0:i1, 2]))
    if k in (i0, i1 - 1):
        return None
    dt = v[k, 2] / GRAVITY
    return float(p[k, 2] + v[k, 2] * dt - 0.5 * GRAVITY * dt * dt)


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def wall_analysis(impacts: Sequence[Impact], truth: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
                  target: Sequence[float] = PAPER_WALL_TARGET, apex_set_point: float | None = None,
                  skip: int = WALL_SKIP, radius: float = BALL_RADIUS) -> WallAnalysis:
    """Score one ball's wall juggling from its impacts (time order) and truth (t, p, v).

    The hit point is the ball centre at first contact, contact point + ``radius`` n (the
    contact point alone sits r below it on a level racket, and the racket is tilted).
    """
    from juggler_control.wall_metrics import DROPS, consecutive_wall_hits, wall_hit_flags
    bodies = [i.body for i in impacts]
    out = WallAnalysis(target=(float(target[0]), float(target[1])),
                       apex_set_point=apex_set_point, skip=skip)
    flags = wall_hit_flags(bodies)
    out.racket_hits = len(flags)
    out.consecutive_wall_hits = consecutive_wall_hits(bodies)
    out.drops = sum(b in DROPS and (k == 0 or bodies[k - 1] not in DROPS)
                    for k, b in enumerate(bodies))
    previous_racket, run, last = -math.inf, 0, -1
    for k, after_wall in flags:
        if any(b in DROPS for b in bodies[last + 1:k]):
            run = 0
        run = run + 1 if after_wall else 0
        impact = impacts[k]
        if after_wall:
            centre = tuple(float(c + radius * n)
                           for c, n in zip(impact.position, impact.normal))
            apex = _flight_apex(*truth, previous_racket, impact.t) if truth is not None else None
            out.hits.append(WallHit(impact.t, centre, apex, run))
        previous_racket, last = impact.t, k
    out.wall_hits = len(out.hits)
    kept = out.hits[skip:]
    if kept:
        e = np.array([h.position[:2] for h in kept]) - np.asarray(out.target)
        out.hit_error_mean = tuple(float(x) for x in e.mean(axis=0))
        out.hit_error_rms = tuple(float(x) for x in np.sqrt((e ** 2).mean(axis=0)))
        out.hit_error_max = tuple(float(x) for x in np.abs(e).max(axis=0))
        apexes = np.array([h.apex for h in kept if h.apex is not None])
        if apexes.size:
            out.apex_mean, out.apex_std = float(apexes.mean()), float(apexes.std())
            if apex_set_point is not None:
                out.apex_rms_error = _rms(apexes - apex_set_point)
    return out


def format_wall(wall: WallAnalysis) -> list[str]:
    """A person's summary lines of a :class:`WallAnalysis`."""
    lines = [f'  wall juggling: {wall.racket_hits} racket hits, {wall.wall_hits} wall hits, '
             f'{wall.consecutive_wall_hits} consecutive without a drop, {wall.drops} drops']
    if wall.hit_error_mean is not None:
        (mx, my), (rx, ry) = wall.hit_error_mean, wall.hit_error_rms
        ax, ay = wall.hit_error_max
        lines.append(f'  hit point (ball centre) - ({wall.target[0]:.3f}, {wall.target[1]:.3f}) '
                     f'over {wall.wall_hits - wall.skip} wall hits after the first {wall.skip}: '
                     f'mean ({mx * 100:+.2f}, {my * 100:+.2f}) cm, RMS ({rx * 100:.2f}, '
                     f'{ry * 100:.2f}) cm, max |e| ({ax * 100:.2f}, {ay * 100:.2f}) cm')
    if wall.apex_mean is not None:
        text = f'  wall-flight apex {wall.apex_mean:.4f} m mean, {wall.apex_std:.4f} m std'
        if wall.apex_rms_error is not None:
            text += (f', RMS error to the set point {wall.apex_set_point:.3f} m '
                     f'{wall.apex_rms_error * 100:.2f} cm')
        lines.append(text)
    return lines


# -- observer --------------------------------------------------------------------------------
def _interp(t_query: np.ndarray, t: np.ndarray, values: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t_query, t, values[:, j]) for j in range(3)])


#: frames after an impact over which the post-impact velocity error is reported
POST_IMPACT_FRAMES = 5
#: states this close before an impact (s) are about the contact, not in flight (ObserverError)
IMPACT_GUARD = 2e-3


def _accuracy(error: ObserverError, ts: np.ndarray, lm: np.ndarray, ep: np.ndarray,
              ev: np.ndarray, impact_times: np.ndarray) -> None:
    """Fill the in-flight and post-impact fields of ``error`` (see ObserverError)."""
    frames = np.unique(lm[lm > 0])
    if frames.size < 2:
        return
    period = float(np.median(np.diff(frames)))
    # last impact at or before each state's time, and the frames it leaves since then
    k = np.searchsorted(impact_times, ts, side='right') - 1
    # (no impact at all: a ball that fell past the paddle; every k is then -1)
    previous = impact_times[np.maximum(k, 0)] if impact_times.size else np.zeros(ts.shape)
    last_impact = np.where(k >= 0, previous, -np.inf)
    following = impact_times[np.minimum(k + 1, impact_times.size - 1)] if impact_times.size \
        else np.full(ts.shape, np.inf)
    next_impact = np.where(k + 1 < impact_times.size, following, np.inf)
    in_flight = (lm > 0) & (last_impact < lm - 3 * period) & (next_impact > ts + IMPACT_GUARD)
    if in_flight.any():
        error.in_flight_samples = int(in_flight.sum())
        error.in_flight_position_rms = float(np.sqrt(np.mean(ep[in_flight] ** 2)))
        error.in_flight_velocity_rms = float(np.sqrt(np.mean(ev[in_flight] ** 2)))
    per_k: list[list[float]] = [[] for _ in range(POST_IMPACT_FRAMES)]
    for t_imp in impact_times:
        after = frames[frames > t_imp][:POST_IMPACT_FRAMES]
        if after.size < POST_IMPACT_FRAMES or t_imp < ts[0]:
            continue
        for j, frame in enumerate(after):
            first = np.flatnonzero(lm >= frame - 1e-9)
            if first.size:
                per_k[j].append(float(ev[first[0]]))
    error.impacts_evaluated = len(per_k[0])
    if per_k[0]:
        error.post_impact_velocity_rms = [float(np.sqrt(np.mean(np.square(e)))) for e in per_k]
        error.post_impact_velocity_max = [float(np.max(e)) for e in per_k]


def flight_velocity(t: np.ndarray, p: np.ndarray, v: np.ndarray,
                    impact_times: np.ndarray) -> np.ndarray:
    """The velocity the truth *positions* fly with: central differences, exact on a parabola.

    ``/sim/ball_truth`` reports MuJoCo's qvel, but its semi-implicit Euler step moves the ball
    by h v_{k+1}, so the positions follow a parabola whose velocity is qvel + g h / 2 (-4.9 mm/s
    in z at h = 1 ms). Cameras see the positions, so an observer can only recover that velocity,
    and it is the one that predicts where the ball will be. (p(t+d) - p(t-d)) / 2d is exact on
    any parabola; samples whose +-d window holds an impact (or an end) keep the reported v.
    """
    out = v.copy()
    if t.size < 3:
        return out
    d_minus, d_plus = t[1:-1] - t[:-2], t[2:] - t[1:-1]
    ok = np.abs(d_plus - d_minus) < 1e-6 * np.maximum(d_plus, 1e-9)  # equal spacing only
    if impact_times.size:
        k = np.searchsorted(impact_times, t[:-2], side='right')  # first impact after t - d
        ok &= ~((k < impact_times.size) & (impact_times[np.minimum(k, impact_times.size - 1)] <= t[2:]))
    central = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    out[1:-1][ok] = central[ok]
    return out


def _observer_errors(truth: dict[int, _Track], states: dict[int, _Track],
                     series: dict[str, Any], impacts: list[Impact]
                     ) -> list[ObserverError]:
    truth_arrays = {}
    for k, tr in truth.items():
        if tr.t:
            tt, pt, vt = tr.arrays()
            hits = np.array(sorted(i.t for i in impacts if i.ball_id == k))
            truth_arrays[k] = (tt, pt, flight_velocity(tt, pt, vt, hits))
    errors = []
    for track_id, track in sorted(states.items()):
        te, pe, ve = track.arrays()
        best: tuple[float, int, np.ndarray, np.ndarray, np.ndarray] | None = None
        for truth_id, (tt, pt, vt) in truth_arrays.items():
            mask = (te >= tt[0]) & (te <= tt[-1])
            if mask.sum() == 0:
                continue
            dp = pe[mask] - _interp(te[mask], tt, pt)
            dv = ve[mask] - _interp(te[mask], tt, vt)
            score = float(np.mean(np.linalg.norm(dp, axis=1)))
            if truth_id == track_id:
                score *= 0.5  # prefer the same id when it is about as close
            if best is None or score < best[0]:
                best = (score, truth_id, te[mask], dp, dv)
        if best is None:
            continue
        _, truth_id, ts, dp, dv = best
        ep, ev = np.linalg.norm(dp, axis=1), np.linalg.norm(dv, axis=1)
        series[f'observer_error/{track_id}'] = (ts, ep, ev)
        error = ObserverError(track_id, truth_id, int(ts.size), float(np.sqrt(np.mean(ep ** 2))),
                              float(np.sqrt(np.mean(ev ** 2))), float(ep.max()))
        if track.last_measurement:
            lm = track.last_measurement_array()[np.isin(te, ts)]
            hits = np.array(sorted(i.t for i in impacts
                                   if i.ball_id == truth_id and i.body in STRIKERS | {'wall'}))
            _accuracy(error, ts, lm, ep, ev, hits)
        errors.append(error)
    return errors


def parse_wall_target(value: str | Sequence[float] | None) -> tuple[float, float] | None:
    """``(x_bd, y_bd)`` from ``"x,y"``, a JSON list or a sequence."""
    if value is None or value == '':
        return None
    if isinstance(value, str):
        text = value.strip()
        value = json.loads(text) if text.startswith('[') else text.split(',')
    numbers = [float(x) for x in value]
    if len(numbers) != 2:
        raise ValueError(f'wall target {value!r}: expected x_bd,y_bd')
    return (numbers[0], numbers[1])


def analyze_bag(bag: str | Path,
                apex_set_point: str | Sequence[float] | None = None,
                wall_target: str | Sequence[float] | None = None) -> RunAnalysis:
    """Analyse one bag. ``apex_set_point`` (x, y, z, or a lone height) defaults to
    custom_data's value; ``wall_target`` (x_bd, y_bd) to custom_data's, else the paper's."""
    bag = Path(bag)
    truth, impacts, states, custom = _read(bag)
    set_point = parse_set_point(apex_set_point) if apex_set_point is not None else \
        parse_set_point(custom.get(APEX_SET_POINT_KEY))
    target = (parse_wall_target(wall_target) or parse_wall_target(custom.get(WALL_TARGET_KEY))
              or PAPER_WALL_TARGET)
    by_ball: dict[int, list[Impact]] = defaultdict(list)
    for impact in impacts:
        by_ball[impact.ball_id].append(impact)
    series: dict[str, Any] = {}
    balls = {}
    for ball_id in sorted(set(truth) | set(by_ball)):
        balls[ball_id] = _analyse_ball(ball_id, truth.get(ball_id), by_ball[ball_id], set_point,
                                       target)
        if truth.get(ball_id) and truth[ball_id].t:
            series[f'truth/{ball_id}'] = truth[ball_id].arrays()
    times = [t for tr in truth.values() for t in (tr.t[0], tr.t[-1]) if tr.t]
    return RunAnalysis(str(bag), min(times, default=0.0), max(times, default=0.0), set_point,
                       balls, _observer_errors(truth, states, series, impacts), series)


# -- experiment statistics (over apexes and impacts of one ball) -------------------------------
@dataclass(frozen=True)
class ApexStats:
    """Apex errors of the striker-started flights against a set point (None: no flights)."""

    flights: int
    height_mean: float | None = None
    height_rms_error: float | None = None
    horizontal_rms_error: float | None = None


def struck_apexes(apexes: Sequence[Apex]) -> list[Apex]:
    """The apexes of flights started by the paddle or racket (not by a release or the floor)."""
    return [a for a in apexes if a.after_body in STRIKERS]


def apex_errors(apexes: Sequence[Apex], set_point: Sequence[float]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Per apex: signed height error (m) and horizontal distance (m) to ``set_point`` (x, y, z)."""
    if not apexes:
        return np.zeros(0), np.zeros(0)
    pos = np.array([a.position for a in apexes], dtype=float)
    height = pos[:, 2] - set_point[2]
    horizontal = np.hypot(pos[:, 0] - set_point[0], pos[:, 1] - set_point[1])
    return height, horizontal


def apex_stats(apexes: Sequence[Apex], set_point: Sequence[float], skip: int = 0) -> ApexStats:
    """Errors of the striker-started apexes after the first ``skip`` of them.

    ``skip = 10`` gives "after the first 10 impacts": the flight started by impact k is apex
    k (1-based) of the striker-started ones.
    """
    kept = struck_apexes(apexes)[skip:]
    if not kept:
        return ApexStats(0)
    height, horizontal = apex_errors(kept, set_point)
    return ApexStats(len(kept), float(np.mean([a.position[2] for a in kept])), _rms(height),
                     _rms(horizontal))


def count_drops(impacts: Sequence[Impact]) -> int:
    """Balls lost: floor contacts that follow something else (a bouncing ball is one drop)."""
    drops, previous = 0, None
    for impact in impacts:
        if impact.body == 'floor' and previous != 'floor':
            drops += 1
        previous = impact.body
    return drops


def _flight_start(apex: Apex, impact_times: np.ndarray) -> float:
    """Time of the last impact before the apex (-inf for the first flight)."""
    k = int(np.searchsorted(impact_times, apex.t)) - 1
    return float(impact_times[k]) if k >= 0 else -math.inf


def flights_after(apexes: Sequence[Apex], impacts: Sequence[Impact], t: float) -> list[Apex]:
    """Striker-started apexes whose flight began after time ``t`` (a set-point change, a kick)."""
    times = np.array(sorted(i.t for i in impacts))
    return [a for a in struck_apexes(apexes) if _flight_start(a, times) > t]


def settling_index(errors: Sequence[float], tolerance: float) -> int | None:
    """Index of the first error from which every later one stays within ``tolerance``.

    None when even the last one is outside (or there are none).
    """
    inside = np.abs(np.asarray(errors, dtype=float)) <= tolerance
    if inside.size == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return int(outside[-1] + 1) if outside.size else 0


def distinct_levels(heights: Sequence[float], tolerance: float = 0.01) -> list[float]:
    """Cluster centres of ``heights``: sorted values split where a gap exceeds ``tolerance``.

    One level is a period-one orbit, two a period-two orbit (Fig. 4 of the paper).
    """
    values = np.sort(np.asarray(heights, dtype=float))
    if values.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(values) > tolerance) + 1
    return [float(group.mean()) for group in np.split(values, cuts)]


def orbit_period(heights: Sequence[float], tolerance: float = 0.02,
                 max_period: int = 4) -> int | None:
    """Smallest p <= max_period for which apex k + p repeats apex k: RMS of h[k+p] - h[k] within
    ``tolerance`` (m). None: no short period (chaos, or still in its transient).

    Sturdier than counting levels near a period doubling, where noise is amplified and one
    branch of the orbit spreads wider than the gap a level count would use.
    """
    h = np.asarray(heights, dtype=float)
    for p in range(1, max_period + 1):
        if h.size < 2 * p:
            break
        if _rms(h[p:] - h[:-p]) <= tolerance:
            return p
    return None


def apex_levels(heights: Sequence[float], period_tolerance: float = 0.02,
                level_gap: float = 0.01) -> tuple[int | None, list[float]]:
    """(period, levels): a periodic orbit's levels are the means of its p phases (sorted);
    without a short period, the gap clusters of :func:`distinct_levels`."""
    period = orbit_period(heights, period_tolerance)
    if period is None:
        return None, distinct_levels(heights, level_gap)
    h = np.asarray(heights, dtype=float)
    return period, sorted(float(h[j::period].mean()) for j in range(period))


@dataclass(frozen=True)
class KickOutcome:
    """What followed one velocity kick at ``t_kick``.

    ``recovered``: ``window`` striker impacts followed without a drop and the last flight of
    that window (started by the second-to-last of them) peaked within ``tolerance`` of the set
    point horizontally. ``complete`` is False when the run ended before the window did.
    """

    t_kick: float
    strikes: int
    dropped: bool
    complete: bool
    recovered: bool
    peak_horizontal_error: float | None
    final_horizontal_error: float | None
    flights_to_recover: int | None


def kick_outcome(impacts: Sequence[Impact], apexes: Sequence[Apex], t_kick: float,
                 set_point: Sequence[float], window: int = 10,
                 tolerance: float = 0.02) -> KickOutcome:
    """Score one kick (see :class:`KickOutcome`); the flight hit by the kick counts first."""
    after = [i for i in impacts if i.t > t_kick]
    strikes = dropped = 0
    for impact in after:
        if impact.body == 'floor':
            dropped = True
            break
        if impact.body in STRIKERS:
            strikes += 1
            if strikes == window:
                break
    end = after[strikes - 1].t if strikes and not dropped else math.inf
    # the kicked flight (started before the kick) and the flights of the window
    flights = [a for a in struck_apexes(apexes) if a.t > t_kick and a.t < end]
    _, horizontal = apex_errors(flights, set_point)
    complete = dropped or strikes == window
    final = float(horizontal[-1]) if horizontal.size else None
    recovered = (complete and not dropped and final is not None and final <= tolerance)
    return KickOutcome(t_kick, strikes, dropped, complete, recovered,
                       float(horizontal.max()) if horizontal.size else None, final,
                       settling_index(horizontal, tolerance))
