"""Observer accuracy: each observer track against the truth ball it follows.

The truth is interpolated at the estimate stamps; "in flight" and "after an impact" errors as
:class:`ObserverError` states them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..scoring import STRIKERS, WALL, Impact
from .reading import Track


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


def _interp(t_query: np.ndarray, t: np.ndarray, values: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t_query, t, values[:, j]) for j in range(3)])


#: frames after an impact over which the post-impact velocity error is reported
POST_IMPACT_FRAMES = 5
#: states this close before an impact (s) are about the contact, not in flight (ObserverError)
IMPACT_GUARD = 2e-3


def score_accuracy(error: ObserverError, ts: np.ndarray, lm: np.ndarray, ep: np.ndarray,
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
        first_after = impact_times[np.minimum(k, impact_times.size - 1)]
        ok &= ~((k < impact_times.size) & (first_after <= t[2:]))
    central = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    out[1:-1][ok] = central[ok]
    return out


def observer_errors(truth: dict[int, Track], states: dict[int, Track],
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
                                   if i.ball_id == truth_id and i.body in STRIKERS | {WALL}))
            score_accuracy(error, ts, lm, ep, ev, hits)
        errors.append(error)
    return errors
