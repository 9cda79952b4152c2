"""The ball observer: several balls, each a `BallFilter` on eq. (2), with data association.

Rizzi & Koditschek 1992 sec. 2.3: the observer turns triangulated positions into full states,
corrects the vision latency and raises the data rate. Here that is time-stamped:

* `BallTracker.update(t_exposure, measurements)` once per stereo frame, in time order (an
  empty list for a frame with nothing seen or a dropped frame);
* `BallTracker.states_at(t)` any number of times, for any output time (the control ticks):
  each filter's state, kept at its last measurement, is predicted to t by eq. (2);
  `BallTracker.states_over(ts)` the same for a frame's whole burst of ticks at once.

Association: each frame, confirmed tracks take measurements by the minimum total cost
(squared Mahalanobis distance against the no-impact prediction, gated by chi-square or, for a
ball that may have been struck, by a distance that covers the largest velocity jump); then
tentative tracks take what is left; what is still left starts tentative tracks. A tentative
track is confirmed after `birth_hits` consistent measurements, coasts through missed frames and
dies after `max_unseen` seconds without a measurement.

Free-running cameras (frame_pairing.py) expose the two images at different times t_l, t_r. The
frame is stamped with their mean t_m and each measurement carries B = velocity_sensitivity
(triangulation.StereoRig.velocity_sensitivity): the triangulated point is x(t_m) + B v(t_m) to
first order (gravity adds g dt^2 / 2 ~ 20 um at dt = 2 ms). The filter takes that as its
measurement model, z = H w with H = [I, B] instead of C = [I, 0] (ball_filter._kf_step, and the
impact re-fit's replays): each hypothesis explains a frame with its own velocity, so after an
impact the frames are not corrected with the pre-impact velocity.

Why this and not a per-camera ray update (two 2-D pixel updates at t_l and t_r): it is the same
first-order model, but it keeps the filter's 3-D position measurement, so the association, the
gates, the re-fit and the flight batches stay as they are (with H for C), and it keeps the
stereo processor free of the observer's state, so a measurement does not depend on when a prior
arrived (lockstep stays deterministic). The first version removed B v_pred from z before the
update with the track's predicted velocity; against the drawn cameras (3 ms offset, one_ball,
20 s lockstep) it left the velocity 209 / 61 cm/s RMS off 1 / 2 frames after an impact (the
synchronized MuJoCo cameras: 14 / 1.4), because the post-impact frames of a re-fit kept their
pre-impact correction (B dv ~ 1 cm at dv ~ 6 m/s). With H = [I, B]: 172 / 1.7 / 2.1 cm/s after
1 / 2 / 3 frames (in flight 1.69 mm, 1.25 cm/s; MuJoCo cameras 1.56 mm, 1.02 cm/s).
The two exposure times go to the filter too (`update`'s exposures): B assumes one flight
between them, and a frame exposed across an impact is not on one (ball_filter._in_contact,
impact_refit's split frames).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Sequence

import numpy as np

from .ball_filter import BallFilter, FilterConfig, ImpactEstimate
from .striker_contact import ContactFinder
from .track_association import assign

__all__ = [
    'BallFilter', 'BallTracker', 'FilterConfig', 'Measurement', 'TrackState', 'TrackStatus',
    'TrackerConfig', 'FrameReport',
]


class TrackStatus(IntEnum):
    """Values of juggler_msgs/BallState status."""

    TRACKING = 0
    COASTING = 1
    LOST = 2


@dataclass(frozen=True)
class Measurement:
    """A triangulated ball position (world frame, m) with its 3x3 covariance (m^2)."""

    position: np.ndarray
    covariance: np.ndarray
    id_hint: int = -1  # id the camera processing gave (informational; association decides)
    #: (3, 3) s: the position is x(t) + B v(t) (cameras exposed at different times); None: zero
    velocity_sensitivity: np.ndarray | None = None




@dataclass(frozen=True)
class TrackerConfig:
    """Track management. Defaults for 60-120 Hz cameras and juggled ping-pong balls.

    birth_hits: consistent measurements before a track is confirmed and reported.
    birth_gate_chi2: NIS gate for a tentative track's next measurement (3 dof, 99.9 %).
    tentative_timeout: a tentative track missing this long (s) is dropped.
    max_unseen: a confirmed track missing this long (s) dies (reported with the reason).
    impact_radius: a confirmed track also accepts a measurement this far (m) from its
        prediction per 1/60 s since its last measurement (a struck ball: |dv| <= ~10 m/s).
    floor_z: a track whose predicted ball centre is below this height (m) dies (None: off).
    striker_horizon: how far (s) past the newest joint state `states_at` may extrapolate the
        striker to predict an impact (lockstep: a tick's state is computed vision_delay ahead of
        the joint states the observer has, up to ~37 ms at 60 Hz and 20 ms delay).
    filter: the per-ball filter's noise and impact parameters.
    """

    birth_hits: int = 3
    birth_gate_chi2: float = 16.27
    tentative_timeout: float = 0.05
    max_unseen: float = 0.3
    impact_radius: float = 0.17
    floor_z: float | None = None
    striker_horizon: float = 0.05
    filter: FilterConfig = field(default_factory=FilterConfig)


@dataclass(frozen=True)
class TrackState:
    id: int
    position: np.ndarray
    velocity: np.ndarray
    covariance: np.ndarray  # 6x6 of [p; v]
    status: TrackStatus
    last_measurement_time: float


@dataclass
class FrameReport:
    """What one `update` did, for the node's diagnostics counters and logs."""

    t: float
    rejected_frame: str | None = None  # why the whole frame was refused (out of order)
    assigned: dict[int, int] = field(default_factory=dict)  # measurement index -> track id
    tentative: list[int] = field(default_factory=list)  # measurement indices kept as tentative
    rejected: list[tuple[int, str]] = field(default_factory=list)  # measurement index, reason
    born: list[int] = field(default_factory=list)
    died: list[tuple[int, str]] = field(default_factory=list)  # track id, reason
    impacts: list[tuple[int, ImpactEstimate]] = field(default_factory=list)  # committed this frame


@dataclass
class _Track:
    filt: BallFilter
    id: int  # -1 while tentative
    hits: int
    last_t: float
    status: TrackStatus = TrackStatus.TRACKING


def _as_measurement(m) -> Measurement:
    if isinstance(m, Measurement):
        return m
    pos, cov = m[0], m[1]
    return Measurement(np.asarray(pos, dtype=float), np.asarray(cov, dtype=float))


class BallTracker:
    """Multi-ball observer: association, birth, coasting, death; states at any time."""

    def __init__(self, cfg: TrackerConfig = TrackerConfig()) -> None:
        self.cfg = cfg
        self._tracks: list[_Track] = []
        self._next_id = 0
        self.last_frame_time = -math.inf

    def _cost_matrix(
        self, tracks: list[_Track], meas: list[Measurement], t: float, gate: float, radius: bool
    ):
        cost = np.full((len(tracks), len(meas)), np.inf)
        for i, tr in enumerate(tracks):
            x_pred, v_pred = np.split(tr.filt.predict(t)[0], 2) if radius else (None, None)
            reach = self.cfg.impact_radius * max(1.0, (t - tr.last_t) * 60.0)
            for j, m in enumerate(meas):
                b = m.velocity_sensitivity
                d2 = tr.filt.nis(t, m.position, m.covariance, b)
                if d2 <= gate:
                    cost[i, j] = d2
                elif radius and np.linalg.norm(
                        m.position - (x_pred if b is None else x_pred + b @ v_pred)) <= reach:
                    cost[i, j] = (
                        gate + 1.0 + math.log1p(d2)
                    )  # admissible, dearer than any gated pair
        return cost

    def update(
        self, t_exposure: float, measurements, contact: ContactFinder | None = None,
        exposures: tuple[float, float] | None = None,
    ) -> FrameReport:
        """Process one stereo frame's measurements (all with exposure time t_exposure).

        contact: where the striker is (striker_contact.StrikerContact), for the impact re-fits;
        None: vision only. exposures: the left and right cameras' own exposure times (their
        mean is t_exposure, each measurement's velocity_sensitivity is for them); None: one.
        """
        t = float(t_exposure)
        rep = FrameReport(t)
        if not t > self.last_frame_time:
            rep.rejected_frame = (
                f'frame at t={t:.6f} s is not after the last frame t={self.last_frame_time:.6f} s '
                '(frames must arrive in time order)'
            )
            return rep
        self.last_frame_time = t
        meas = [_as_measurement(m) for m in measurements]
        free = []
        for j, m in enumerate(meas):
            b = m.velocity_sensitivity
            if m.position.shape != (3,) or m.covariance.shape != (3, 3) or not (
                np.all(np.isfinite(m.position)) and np.all(np.isfinite(m.covariance))
            ) or (b is not None and (np.shape(b) != (3, 3) or not np.all(np.isfinite(b)))):
                rep.rejected.append((j, 'expected a finite 3-vector position, 3x3 covariance and '
                                        '3x3 velocity_sensitivity (or None)'))
            else:
                free.append(j)
        gate = self.cfg.filter.gate_chi2
        # Confirmed tracks first, then tentative ones, each from the measurements left over.
        for confirmed in (True, False):
            tracks = [tr for tr in self._tracks if (tr.id >= 0) == confirmed]
            cand = [meas[j] for j in free]
            g = gate if confirmed else self.cfg.birth_gate_chi2
            cols = assign(
                self._cost_matrix(tracks, cand, t, g, confirmed), miss_cost=2.0 * g + 10.0
            )
            taken = set()
            for tr, c in zip(tracks, cols):
                if c < 0:
                    continue
                j = free[c]
                taken.add(j)
                res = tr.filt.update(t, meas[j].position, meas[j].covariance, contact,
                                     meas[j].velocity_sensitivity, exposures)
                tr.hits += 1
                tr.last_t = t
                tr.status = TrackStatus.TRACKING
                if res.impact_committed and res.impact.hypothesis not in ('none', 'outlier'):
                    rep.impacts.append((tr.id, res.impact))
                if confirmed:
                    rep.assigned[j] = tr.id
                else:
                    rep.tentative.append(j)
            free = [j for j in free if j not in taken]
        for j in free:
            self._tracks.append(
                _Track(
                    BallFilter(t, meas[j].position, meas[j].covariance, self.cfg.filter), -1, 1, t
                )
            )
            rep.tentative.append(j)
        self._manage(t, rep)
        return rep

    def _manage(self, t: float, rep: FrameReport) -> None:
        keep = []
        for tr in self._tracks:
            unseen = t - tr.last_t
            if tr.id < 0:
                if unseen > self.cfg.tentative_timeout:
                    continue  # never reported, so its end is not a death
                if tr.hits >= self.cfg.birth_hits:
                    tr.id, self._next_id = self._next_id, self._next_id + 1
                    rep.born.append(tr.id)
                keep.append(tr)
                continue
            if unseen > 0.0:
                tr.status = TrackStatus.COASTING
            reason = None
            if unseen > self.cfg.max_unseen:
                reason = f'unseen for {unseen:.3f} s > max_unseen {self.cfg.max_unseen:.3f} s'
            elif self.cfg.floor_z is not None and tr.filt.predict(t)[0][2] < self.cfg.floor_z:
                reason = f'below floor_z {self.cfg.floor_z:.3f} m'
            if reason is None:
                keep.append(tr)
            else:
                rep.died.append((tr.id, reason))
        self._tracks = keep

    def states_at(self, t: float, contact: ContactFinder | None = None) -> list[TrackState]:
        """Confirmed tracks predicted by eq. (2) to time t (latency correction), id order.

        contact: where the striker is; a flight that meets it before t is carried through the
        impact by eq. (3) (`BallFilter.predict_through`). None: eq. (2) alone.
        """
        return self.states_over([t], contact)[0]

    def states_over(self, ts: Sequence[float], contact: ContactFinder | None = None
                    ) -> list[list[TrackState]]:
        """`states_at` at each of the times ts (a burst of control ticks, no `update` between
        them): one list per time, the same states, with the work shared across the times
        (`BallFilter.predict_over`: one contact search and one batched eq. (2) per track)."""
        times = np.asarray(ts, dtype=float).reshape(-1)
        tracks = sorted((tr for tr in self._tracks if tr.id >= 0), key=lambda tr: tr.id)
        per_track = [tr.filt.predict_over(times, contact, self.cfg.striker_horizon)
                     for tr in tracks]
        return [[TrackState(tr.id, xs[k, :3], xs[k, 3:], ps[k], tr.status, tr.last_t)
                 for tr, (xs, ps) in zip(tracks, per_track)] for k in range(len(times))]

    def reset(self) -> None:
        """Forget every track (e.g. after a /reset_balls service call); ids keep counting."""
        self._tracks = []
        self.last_frame_time = -math.inf
