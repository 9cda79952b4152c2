"""The impact re-fit of one ball's filter: which impact explains the frames, and when.

At an impact (Rizzi & Koditschek 1992, eq. 3) the velocity jumps and the flight model of
eq. (2) breaks; :class:`ImpactRefit` (the re-fitting half of ball_filter.BallFilter) replays
the frames around the flagged one under each velocity-jump hypothesis and impact time and
averages them by marginal likelihood (see ball_filter's module docstring for the model).

Free-running cameras expose the two images of a frame a few ms apart; an impact time tried
between them splits the frame (one image before the jump, one after). That frame is then one
linear measurement of both flights (flight_batch.split_update), not a point of the flight after
the jump: the jump comes before the first frame with an exposure after it. (A frame across or
on a contact the joint states predict is left out before it gets here: BallFilter._in_contact.)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import flight_batch
from .kalman_flight import Record, camera_sensitivities, flight_transition, kf_step
from .striker_contact import Contact, ContactFinder


@dataclass(frozen=True)
class ImpactHypothesis:
    """Prior on the velocity jump Delta at an impact: N(0, sigma_axial^2 a a^T + sigma_lateral^2 (I
    - a a^T)).

    axis None means isotropic (sigma_axial everywhere). prior is the hypothesis' prior probability.
    """

    name: str
    axis: tuple[float, float, float] | None
    sigma_axial: float
    sigma_lateral: float
    prior: float
    # Eq. (3)'s restitution law (contacts only): the normal jump is predicted from the
    # pre-impact state and the face's speed, sigma_axial is replaced by the law's own spread.
    restitution_law: bool = False

    def covariance(self) -> np.ndarray:
        """The jump's covariance (3x3, read-only: one array per hypothesis, made once)."""
        return _covariance(self)


@functools.lru_cache(maxsize=256)
def _covariance(h: ImpactHypothesis) -> np.ndarray:
    if h.axis is None:
        cov = h.sigma_axial**2 * np.eye(3)
    else:
        a = np.asarray(h.axis, dtype=float)
        a = a / np.linalg.norm(a)
        aa = np.outer(a, a)
        cov = h.sigma_axial**2 * aa + h.sigma_lateral**2 * (np.eye(3) - aa)
    cov.flags.writeable = False
    return cov


# Defaults for paddle juggling (eq. 3 with a near-horizontal paddle: Delta along z). "tilted"
# covers a paddle a few degrees off horizontal (the mirror law tilts it to steer), "general" any
# impact (arm, wall, racket). A wall juggle adds ImpactHypothesis('wall', (1, 0, 0), ...).
DEFAULT_IMPACTS = (
    ImpactHypothesis('paddle', (0.0, 0.0, 1.0), 10.0, 0.02, 0.4),
    ImpactHypothesis('tilted', (0.0, 0.0, 1.0), 10.0, 0.5, 0.3),
    ImpactHypothesis('general', None, 10.0, 10.0, 0.3),
)


# Contact hypotheses (a striker contact predicted from the joint states): the jump is along the
# contact normal (axis None here = "the contact's normal"). 'contact': eq. (3) as it stands, a
# frictionless face changes only the normal velocity (the simulator's striker and wall are
# condim 1); 'contact_spin': a real ball's friction and spin change the tangential one too.
# 'contact_e3': 'contact' with eq. (3)'s restitution law as the prior on the normal speed (when
# the surface has a restitution in FilterConfig.restitution; else its prior goes to the others),
# and a tangential jump of 2 mm/s only: the pre-impact flight's tangential velocity then carries
# through the impact, so the frames of every flight keep counting in depth (the stereo's noisy
# axis, horizontal here). The simulator's paddle changes the tangential velocity by < 0.02 mm/s
# (one_ball bag, /sim/impacts against the FK normal); 20 mm/s here cost 0.3 mm of in-flight
# position RMS (docs/results.md). A real ball's friction and spin fall to 'contact_spin'.
DEFAULT_CONTACTS = (
    ImpactHypothesis('contact_e3', None, 0.0, 0.002, 0.4, restitution_law=True),
    ImpactHypothesis('contact', None, 10.0, 0.02, 0.2),
    ImpactHypothesis('contact_spin', None, 10.0, 0.5, 0.2),
)


def _jump_covariance(h: ImpactHypothesis, normal: np.ndarray) -> np.ndarray:
    """h's covariance with its axis set to the contact normal."""
    return ImpactHypothesis(
        h.name, tuple(normal), h.sigma_axial, h.sigma_lateral, h.prior
    ).covariance()


@dataclass(frozen=True)
class ImpactEstimate:
    """Result of an impact re-fit: the most probable explanation and the collapsed state."""

    time: float  # most probable impact time (nan for 'none' / 'outlier')
    hypothesis: str  # most probable: 'none', 'outlier' or an ImpactHypothesis name
    probability: float  # posterior probability of that hypothesis
    velocity_before: np.ndarray | None
    velocity_after: np.ndarray


@dataclass(frozen=True)
class _ContactPrior:
    """A predicted striker contact, its time's standard deviation (s), and eq. (3)'s
    restitution there (None: no restitution law for this surface)."""

    contact: Contact
    sigma_t: float
    restitution: float | None = None


@dataclass
class _PlainReplay:
    """A no-jump replay's state after its first `done` records (`ImpactRefit._replay`)."""

    skip: int  # the record left out (-1: none)
    x: np.ndarray
    p: np.ndarray
    t: float
    total: float = 0.0  # log-likelihood of the records taken
    done: int = 0


@dataclass
class _BatchReplay:
    """A batch replay's candidates (`ImpactRefit._replay_batch`'s arguments) and their state
    after the first `done` records: the running sums of the loop, carried on as frames come."""

    jump_covs: np.ndarray
    t_is: np.ndarray
    anchored: np.ndarray | None
    law: np.ndarray | None
    x: np.ndarray
    p: np.ndarray
    t: np.ndarray
    jumped: np.ndarray
    total: np.ndarray
    done: int = 0


@dataclass(frozen=True)
class _Candidates:
    """A re-fit's impact candidates (`ImpactRefit._candidates`), in the mixture's order."""

    lo: float
    hi: float
    width: float  # the vision-only grid's cell
    vision_share: float  # the vision-only hypotheses' share of the impact prior
    covs: dict  # hypothesis name -> velocity-jump covariance
    laws: frozenset  # names of the candidates with eq. (3)'s restitution prior
    names: list  # per candidate
    jump_covs: np.ndarray  # (K, 3, 3)
    t_is: np.ndarray  # (K,)
    anchored: np.ndarray  # (K,) bool
    law: np.ndarray | None  # (K,) bool, None: no law candidate
    log_prior: np.ndarray  # (K,)
    # name -> the indices of its candidates in the mixture (none, outlier, then these K)
    groups: dict = field(default_factory=dict)


def _groups(names: list[str]) -> dict[str, np.ndarray]:
    """Each name's indices in `names`, the names in order of first appearance."""
    out: dict[str, list[int]] = {}
    for k, name in enumerate(names):
        out.setdefault(name, []).append(k)
    return {name: np.array(idx) for name, idx in out.items()}


@dataclass
class _Progress:
    """One re-fit's replays so far: its frames only append records, and the candidates stay
    the same (the look-back, the flagged frame, the contact are fixed when the re-fit opens),
    so each frame carries the replays on by its new record instead of running them again."""

    records: list  # the re-fit's record list these replays belong to (identity)
    i_flag: int
    contact: _ContactPrior | None  # the contact the candidates were built for (identity)
    cands: _Candidates
    none: _PlainReplay
    outlier: _PlainReplay
    batch: _BatchReplay
    # The base flight (no jump) as two alike rows: fresh[j] is its (x, p, t, log-likelihood)
    # before record j, the start of any batch whose first jump comes at record j.
    fresh: list = field(default_factory=list)
    # The other batch replays of this re-fit (the peak search's), by their candidates.
    batches: dict = field(default_factory=dict)


@dataclass(frozen=True)
class _KeptReplay:
    """A committed re-fit's most probable explanation, as `ImpactRefit._replay`'s arguments
    on its records and contact: its records (the states before each) seed the next impact's
    look-back. They are replayed only when that look-back is taken (`ImpactRefit.look_back`):
    a look-back is cfg.impact_lookback frames, so after that many plain frames they are gone
    unused, which is the usual case."""

    records: list
    contact: _ContactPrior | None
    jump_cov: np.ndarray | None
    t_i: float
    skip: int = -1
    anchored: bool = False
    law: bool = False


#: stands in the filter's history for a record of `_KeptReplay` not replayed yet
KEPT = object()


class ImpactRefit:
    """The re-fit half of BallFilter (its state: cfg, x, p, t, the re-fit's records, the contact).

    Needs the host's `_carry` (eq. 2 with process noise), `_eq3` (eq. 3 on candidates) and a
    `_progress` attribute (None when no re-fit is open).
    """

    def _anchor(self, t_i: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The contact's plane measurement for impact times t_i: (n, targets of n . b, variance).

        When the velocity turns, the ball centre is one radius off the face minus how far the
        gap has closed since the touch: closing speed x delay, delay uniform on
        [0, contact_duration] (mean and variance of that uniform; eq. 3's impact is where the
        pre- and post-impact flights meet). The face moves with its normal speed meanwhile.
        """
        cfg, c = self.cfg, self._contact.contact
        closing_len = c.closing_speed * cfg.contact_duration
        target = float(c.normal @ c.position) + c.surface_speed * (t_i - c.time) - 0.5 * closing_len
        return c.normal, target, closing_len**2 / 12.0 + cfg.contact_surface_sigma**2

    def _find_contact(self, finder: ContactFinder) -> _ContactPrior | None:
        """The contact of the pre-impact flight with a striking surface before the flagged
        frame, with the standard deviation (s) of its time and the face's normal speed.

        Asked from the re-fit's base state, then once more from the base updated with the
        look-back frames that came before that contact (pre-impact frames: their flight is the
        better one to extrapolate, by ~1 frame less).
        """
        recs = self._refit
        lo, hi = recs[0].t_before, recs[-1].t
        x, p, t = recs[0].x_before, recs[0].p_before, recs[0].t_before
        c = finder.first_contact(x, t, lo, hi)
        pre = [rec for rec in recs[:-1] if c is not None and rec.t < c.time]
        if pre:
            for rec in pre:
                x, p, _ = kf_step(x, p, t, rec.t, rec.z, rec.r, self.cfg.accel_noise_density, rec.b)
                t = rec.t
            c = finder.first_contact(x, t, t, hi) or c
        if c is None or not c.closing_speed > 0.0:
            return None
        p_pos = self._carry(x, p, c.time - t)[1][:3, :3]
        sigma_t = math.sqrt(float(c.normal @ p_pos @ c.normal)) / c.closing_speed
        return _ContactPrior(c, sigma_t, self._restitution(c))

    def _law_jump(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (3) with the contact's restitution and face speed on candidates (K, 6) / (K, 6,
        6)."""
        return self._eq3(x, p, self._contact.contact, self._contact.restitution)

    def _jump(self, x: np.ndarray, p: np.ndarray, s: np.ndarray, t_is: np.ndarray,
              jump_covs: np.ndarray, anchored: np.ndarray | None, law: np.ndarray | None):
        """Eq. (2) over s (K,) to the impact times t_is, then the jump, for K candidates.

        anchored: the contact's plane measurement at t_i first (`_anchor`); law: eq. (3)'s map
        before the jump covariance is added (`_law_jump`). Returns (the pre-jump states and
        covariances at t_i, the post-jump ones, Cov(post, pre), the anchor's log-likelihoods).
        """
        x, p = flight_batch.predict(x, p, s, self.cfg.accel_noise_density)
        ll = np.zeros(len(t_is))
        if anchored is not None and anchored.any():
            n, target, var = self._anchor(t_is[anchored])
            x[anchored], p[anchored], ll[anchored] = flight_batch.plane_update(
                x[anchored], p[anchored], n, target, var)
        xj, pj, cross = x.copy(), p.copy(), p.copy()
        if law is not None and law.any():
            xj[law], pj[law] = self._law_jump(x[law], p[law])
            c = self._contact.contact
            m = flight_batch.restitution_map(c.normal, self._contact.restitution)
            cross[law, 3:, :] = m @ p[law, 3:, :]  # Cov(M v- + ..., [p; v-])
        pj[:, 3:, 3:] += jump_covs
        return x, p, xj, pj, cross, ll

    def _replay(self, jump_cov: np.ndarray | None, t_i: float, skip: int = -1, keep: bool = False,
                anchored: bool = False, law: bool = False):
        """Run the buffered measurements from the base state, adding jump_cov to the velocity
        covariance at t_i (None: no jump) and leaving out record `skip`; anchored: the contact's
        plane measurement at t_i first (`_anchor`); law: eq. (3)'s map before the jump
        (`_law_jump`). A frame whose exposures straddle t_i is the split measurement of both
        flights (flight_batch.split_update).

        Returns (log-likelihood of the used measurements, x, p, kept records).
        """
        if jump_cov is not None:
            ll, x, p, kept = self._replay_batch(jump_cov[None], np.array([t_i]),
                                                np.array([anchored]), np.array([law]), keep)
            return float(ll[0]), x[0], p[0], kept
        kept = [] if keep else None
        run = self._advance_plain(self._start_plain(skip), kept)
        return run.total, run.x, run.p, kept

    def _start_plain(self, skip: int = -1) -> _PlainReplay:
        """A no-jump replay (`_replay` with jump_cov None) at the re-fit's base state."""
        rec = self._refit[0]
        return _PlainReplay(skip, rec.x_before, rec.p_before, rec.t_before)

    def _advance_plain(self, run: _PlainReplay, kept: list | None = None,
                       until: int | None = None) -> _PlainReplay:
        """Carry a no-jump replay on through the records it has not taken yet (up to record
        `until`, exclusive; None: all)."""
        q = self.cfg.accel_noise_density
        recs = self._refit
        end = len(recs) if until is None else until
        for k in range(run.done, end):
            rec = recs[k]
            if k == run.skip:
                continue
            if kept is not None:
                kept.append(replace(rec, x_before=run.x, p_before=run.p, t_before=run.t))
            run.x, run.p, ll = kf_step(run.x, run.p, run.t, rec.t, rec.z, rec.r, q, rec.b)
            run.t = rec.t
            run.total += ll
        run.done = end
        return run

    def _replay_batch(
        self,
        jump_covs: np.ndarray,
        t_is: np.ndarray,
        anchored: np.ndarray | None = None,
        law: np.ndarray | None = None,
        keep: bool = False,
    ):
        """`_replay` for K (jump covariance (K, 3, 3), impact time (K,), anchored (K,) bool,
        law (K,) bool) candidates at once.

        Returns (log-likelihoods (K,), states (K, 6), covariances (K, 6, 6)); see flight_batch.
        keep: also the records of candidate 0 with the states before each (a split frame, taken
        in at the jump, is not among them: its information is in the states after it).
        """
        kept = [] if keep else None
        if keep or len(t_is) < 2 or self._progress is None:
            run = self._advance_batch(self._start_batch(jump_covs, t_is, anchored, law), kept)
        else:
            # The peak search asks for the same candidates again on the next frame while its
            # peak stays in the same cells: their replay is then carried on by the new record.
            key = (t_is.tobytes(), jump_covs.tobytes(),
                   None if anchored is None else anchored.tobytes(),
                   None if law is None else law.tobytes())
            runs = self._progress.batches
            if key not in runs:
                runs[key] = self._start_fresh(jump_covs, t_is, anchored, law)
            run = self._advance_batch(runs[key])
        if keep:
            return run.total, run.x, run.p, kept
        return run.total, run.x, run.p

    def _start_batch(self, jump_covs: np.ndarray, t_is: np.ndarray,
                     anchored: np.ndarray | None = None,
                     law: np.ndarray | None = None) -> _BatchReplay:
        """K candidates (`_replay_batch`'s arguments) at the re-fit's base state."""
        rec, k = self._refit[0], len(t_is)
        return _BatchReplay(jump_covs, t_is, anchored, law,
                            np.repeat(rec.x_before[None, :], k, axis=0),
                            np.repeat(rec.p_before[None, :, :], k, axis=0),
                            np.full(k, rec.t_before), np.zeros(k, dtype=bool), np.zeros(k))

    def _start_fresh(self, jump_covs: np.ndarray, t_is: np.ndarray,
                     anchored: np.ndarray | None = None,
                     law: np.ndarray | None = None) -> _BatchReplay:
        """`_start_batch`, carried to the first record at which one of the K >= 2 candidates
        jumps: up to there each is the base flight, which the open re-fit keeps (`_Progress`
        fresh; computed once, the peak search's batches all start from it)."""
        recs, fresh, k = self._refit, self._progress.fresh, len(t_is)
        first = min(t_is)
        j0 = next((j for j, rec in enumerate(recs) if rec.t_last > first), len(recs))
        if not fresh:
            run = self._start_batch(np.zeros((2, 3, 3)), np.full(2, math.inf))
            fresh.append((run.x, run.p, float(run.t[0]), run.total.copy()))
        while len(fresh) <= j0:
            x, p, t, total = fresh[-1]
            run = _BatchReplay(None, np.full(2, math.inf), None, None, x, p, np.full(2, t),
                               np.zeros(2, dtype=bool), total.copy(), len(fresh) - 1)
            run = self._advance_batch(run, until=len(fresh))
            fresh.append((run.x, run.p, float(run.t[0]), run.total.copy()))
        x, p, t, total = fresh[j0]
        return _BatchReplay(jump_covs, t_is, anchored, law, np.repeat(x[:1], k, axis=0),
                            np.repeat(p[:1], k, axis=0), np.full(k, t),
                            np.zeros(k, dtype=bool), np.full(k, total[0]), j0)

    def _advance_batch(self, run: _BatchReplay, kept: list | None = None,
                       until: int | None = None) -> _BatchReplay:
        """Carry a batch replay on through the records it has not taken yet; kept: collects
        candidate 0's records with the states before each (see `_replay_batch`)."""
        q = self.cfg.accel_noise_density
        recs = self._refit
        t_is, anchored, law, jump_covs = run.t_is, run.anchored, run.law, run.jump_covs
        x, p, t, jumped, total = run.x, run.p, run.t, run.jumped, run.total
        k = len(t_is)
        end = len(recs) if until is None else until
        for rec in recs[run.done:end]:
            # The jump comes before the first frame one of whose exposures is after it.
            now = ~jumped & (rec.t_last > t_is)
            split = np.zeros(k, dtype=bool)
            if now.any():
                xa, pa, xj, pj, cross, ll = self._jump(
                    x[now], p[now], t_is[now] - t[now], t_is[now], jump_covs[now],
                    None if anchored is None else anchored[now], None if law is None else law[now])
                total[now] += ll
                if rec.exposures is not None:
                    split = now & (t_is > min(rec.exposures)) & (t_is < max(rec.exposures))
                sp = split[now]
                if sp.any():
                    b_l, b_r = camera_sensitivities(rec)
                    ts = t_is[now][sp]
                    xj[sp], pj[sp], ll = flight_batch.split_update(
                        xa[sp], pa[sp], xj[sp], pj[sp], cross[sp], rec.exposures[0] - ts,
                        rec.exposures[1] - ts, b_l, b_r, rec.z, rec.r)
                    total[np.flatnonzero(now)[sp]] += ll
                x[now], p[now], t[now], jumped[now] = xj, pj, t_is[now], True
            if kept is not None and not split[0]:
                kept.append(replace(rec, x_before=x[0].copy(), p_before=p[0].copy(),
                                    t_before=float(t[0])))
            fresh = np.flatnonzero(~jumped)
            if len(fresh) > 2:
                # The candidates not yet jumped are all on the base flight, alike: two of them
                # stand for the rest (a batch of two or more rows gives each row the bits it
                # gets in any larger one, a batch of one does not).
                rows = np.concatenate([fresh[:2], np.flatnonzero(jumped)])
                x, p, total = self._step(x, p, t, total, split, rec, rows, fresh)
            else:
                xp, pp = flight_batch.predict(x, p, rec.t - t, q)
                xu, pu, ll = flight_batch.update(xp, pp, rec.z, rec.r, rec.b)
                x, p = np.where(split[:, None], xp, xu), np.where(split[:, None, None], pp, pu)
                total += np.where(split, 0.0, ll)
            t[:] = rec.t
        run.x, run.p, run.done = x, p, end
        return run

    def _step(self, x: np.ndarray, p: np.ndarray, t: np.ndarray, total: np.ndarray,
              split: np.ndarray, rec, rows: np.ndarray, fresh: np.ndarray):
        """`_advance_batch`'s eq. (2) and measurement update of record rec on candidates
        `rows` only, rows[0] copied to the `fresh` ones (not jumped: alike); split candidates
        keep their prediction (the split frame is taken in at the jump)."""
        q = self.cfg.accel_noise_density
        xp, pp = flight_batch.predict(x[rows], p[rows], rec.t - t[rows], q)
        xu, pu, ll = flight_batch.update(xp, pp, rec.z, rec.r, rec.b)
        sp = split[rows]
        x, p = np.empty_like(x), np.empty_like(p)
        x[rows], p[rows] = np.where(sp[:, None], xp, xu), np.where(sp[:, None, None], pp, pu)
        x[fresh], p[fresh] = xu[0], pu[0]
        total[rows] += np.where(sp, 0.0, ll)
        total[fresh[2:]] += ll[0]
        return x, p, total

    def _peak_time(
        self, cov: np.ndarray, a: float, b: float, points: int = 9, levels: int = 4
    ) -> float:
        """Impact time of largest likelihood on [a, b]: nested grids, each +-1 cell of the last.

        Batched grids instead of a golden-section search: 4 levels of 9 candidates resolve
        (b - a) / 8 / 4^3 (~20 us for a 60 Hz frame interval) in 4 batched replays, where the
        golden section needed 14 sequential ones. Grids also do not assume a unimodal peak.
        """
        best = 0.5 * (a + b)
        for _ in range(levels):
            ts = np.linspace(a, b, points)
            ll = self._replay_batch(np.repeat(cov[None], points, axis=0), ts)[0]
            j = int(np.argmax(ll))
            best, step = float(ts[j]), (b - a) / (points - 1)
            a, b = max(a, best - step), min(b, best + step)
        return best

    def _refit_impact(self, keep: bool = True) -> ImpactEstimate:
        """Bayesian model average over {no impact, outlier, impact hypothesis x impact time}.

        Every candidate explains the same buffered measurements, so their log-likelihoods (the
        marginal likelihoods of linear-Gaussian models) are comparable. The impact time has a
        uniform prior between the base state and the first flagged measurement and is integrated
        on a grid, the best hypothesis' peak by Laplace's method. The filter takes the
        moment-matched mixture: with one post-impact frame the impact time is unknown and the
        covariance says so.

        Position continuity at the impact (the replay carries the pre-impact state to t_i and
        only the velocity jumps) constrains the impact time, not the post-impact normal speed:
        any post-impact line meets the pre-impact parabola somewhere, so t_i moves with it
        (test_impact_information.py shows the normal-speed error equals a free fit's).

        A predicted striker contact (self._contact) adds the contact hypotheses: impact time
        uniform over the contact duration (widened by the contact time's uncertainty), integrated on
        a grid of cfg.contact_time_steps points; jump along the contact normal (eq. 3). They take
        their priors' share of the impact probability, the vision-only hypotheses the rest.

        A re-fit's frames only append records and its candidates stay the same (`_Progress`),
        so the replays are carried on by the new record, not run again from the base. keep:
        the re-fit's last frame: also the replay of the most probable explanation whose records
        seed the next impact's look-back (`_kept`, replayed by `look_back` when it is used).
        """
        cfg, recs = self.cfg, self._refit
        i_flag = len(recs) - self._n_after_flag
        # an impact up to the flagged frame's later exposure shows in it (a split frame)
        lo, hi = recs[0].t_before, recs[i_flag].t_last
        prog = self._progress
        if prog is None or prog.records is not recs or prog.i_flag != i_flag \
                or prog.contact is not self._contact:
            cands = self._candidates(lo, hi, i_flag)
            none = self._advance_plain(self._start_plain(), until=i_flag)
            # 'outlier' leaves out the flagged record: up to it, it is 'none'
            outlier = replace(none, skip=i_flag)
            prog = _Progress(recs, i_flag, self._contact, cands, none, outlier, self._start_batch(
                cands.jump_covs, cands.t_is, cands.anchored, cands.law))
            self._progress = prog
        cands = prog.cands
        none = self._advance_plain(prog.none)
        outlier = self._advance_plain(prog.outlier)
        run = self._advance_batch(prog.batch)
        width, vision_share, covs, laws = cands.width, cands.vision_share, cands.covs, cands.laws
        names = full_names = ['none', 'outlier', *cands.names]
        times = np.concatenate([[math.nan, math.nan], cands.t_is])
        log_ws = np.concatenate([
            [none.total + math.log(cfg.no_impact_prior),
             outlier.total + math.log(cfg.outlier_prior * cfg.clutter_density)],
            run.total + cands.log_prior])
        xs = np.concatenate([none.x[None], outlier.x[None], run.x])
        ps = np.concatenate([none.p[None], outlier.p[None], run.p])
        best = 2 + int(np.argmax(log_ws[2:]))
        best_name = names[best]
        if best_name in {h.name for h in cfg.impact_hypotheses}:
            peak = self._laplace(best_name, float(times[best]), lo, hi, width, vision_share)
            if peak is not None:  # the grid of that hypothesis gives way to its peak
                rest = np.array([nm != best_name for nm in names])
                names = [nm for nm in names if nm != best_name] + [best_name]
                times = np.append(times[rest], peak[3])
                log_ws = np.append(log_ws[rest], peak[0])
                xs = np.concatenate([xs[rest], peak[1][None]])
                ps = np.concatenate([ps[rest], peak[2][None]])
        w = np.exp(log_ws - log_ws.max())
        w /= w.sum()
        x_mean = w @ xs
        dx = xs - x_mean
        p_mean = np.einsum('k,kij->ij', w, ps) + (dx.T * w) @ dx
        groups = cands.groups if names is full_names else _groups(names)
        probs = {nm: float(w[idx].sum()) for nm, idx in groups.items()}
        map_name = max(probs, key=probs.get)
        i_map = int(groups[map_name][np.argmax(w[groups[map_name]])])
        t_map = float(times[i_map])
        if keep:
            # The records of the most probable explanation seed the next impact's look-back.
            if map_name in ('none', 'outlier'):
                self._kept = _KeptReplay(recs, self._contact, None, math.inf,
                                         i_flag if map_name == 'outlier' else -1)
            else:
                self._kept = _KeptReplay(recs, self._contact, covs[map_name], t_map, -1,
                                         ':' in map_name, map_name in laws)
            self._progress = None
        self.x, self.p, self.t = x_mean, 0.5 * (p_mean + p_mean.T), recs[-1].t
        v_before = None
        if map_name not in ('none', 'outlier'):
            v_before = self.predict_base(t_map)[3:]
        return ImpactEstimate(t_map, map_name, probs[map_name], v_before, x_mean[3:].copy())

    def _candidates(self, lo: float, hi: float, i_flag: int) -> _Candidates:
        """The impact candidates of a re-fit on [lo, hi] flagged at record i_flag: (hypothesis,
        impact time) batches, each hypothesis with its covariance, grid and log prior per
        point; with a predicted striker contact (self._contact) the contact hypotheses first."""
        cfg = self.cfg
        n = cfg.impact_time_steps * (i_flag + 1)
        width = (hi - lo) / n
        covs = {h.name: h.covariance() for h in cfg.impact_hypotheses}
        grid = lo + (np.arange(n) + 0.5) * width
        # Candidate batches: (hypothesis, its covariance, its impact-time grid, log prior per
        # point).
        vision_share = 1.0
        batches = []
        laws: set[str] = set()  # names of the candidates with eq. (3)'s restitution prior
        if self._contact is not None and cfg.contact_hypotheses:
            c, sigma_t = self._contact.contact, self._contact.sigma_t
            m, spread = cfg.contact_time_steps, cfg.contact_time_sigmas * sigma_t
            t0, t1 = max(lo, c.time - spread), min(hi, c.time + cfg.contact_duration + spread)
            if t1 > t0:
                share = sum(h.prior for h in cfg.contact_hypotheses)
                vision_share = max(0.0, 1.0 - share)
                used = [h for h in cfg.contact_hypotheses
                        if not h.restitution_law or self._contact.restitution is not None]
                # A law-less surface: the contact hypotheses left keep the contacts' share.
                scale = share / max(sum(h.prior for h in used), 1e-300)
                c_grid = t0 + (np.arange(m) + 0.5) * ((t1 - t0) / m)
                for h in used:
                    name = f'{h.name}:{c.surface}'
                    covs[name] = _jump_covariance(h, c.normal)
                    if h.restitution_law:
                        laws.add(name)
                    batches.append((name, covs[name], c_grid, math.log(scale * h.prior / m)))
        if vision_share > 0.0:
            for h in cfg.impact_hypotheses:
                batches.append((h.name, covs[h.name], grid, math.log(vision_share * h.prior / n)))
        return _Candidates(
            lo, hi, width, vision_share, covs, frozenset(laws),
            [name for name, _, g, _ in batches for _ in range(len(g))],
            np.concatenate([np.repeat(cv[None], len(g), axis=0) for _, cv, g, _ in batches]),
            np.concatenate([g for _, _, g, _ in batches]),
            np.concatenate([np.full(len(g), ":" in name) for name, _, g, _ in batches]),
            np.concatenate([np.full(len(g), name in laws) for name, _, g, _ in batches])
            if laws else None,
            np.concatenate([np.full(len(g), log_w) for _, _, g, log_w in batches]),
            _groups(['none', 'outlier'] + [name for name, _, g, _ in batches for _ in g]))

    def _laplace(self, name: str, t_c: float, lo: float, hi: float, width: float, share: float
                 ) -> tuple[float, np.ndarray, np.ndarray, float] | None:
        """The refined peak of vision-only hypothesis `name`, best on its grid at t_c
        (Laplace's method): (log evidence, x, P, t*) to replace its grid, or None.

        Maximise, then integrate when the peak is narrower than a grid cell (the usual case
        from 2 post-impact frames on). The velocity depends strongly on the impact time, so its
        uncertainty must enter the covariance: P + var_t (dx/dt)(dx/dt)^T. Without it the
        filter is overconfident in v_z.
        """
        h = next(h for h in self.cfg.impact_hypotheses if h.name == name)
        cov = h.covariance()
        t_star = self._peak_time(cov, max(lo, t_c - width), min(hi, t_c + width))
        eps = min(2e-4, 0.25 * width)
        (l0, lm, lp), (x0, xm, xp), (p0, _, _) = self._replay_batch(
            np.repeat(cov[None], 3, axis=0), np.array([t_star, t_star - eps, t_star + eps]))
        curv = (2.0 * l0 - lm - lp) / eps**2
        if not (curv > 0.0 and curv * (0.5 * width) ** 2 > 1.0):
            return None
        var_t = 1.0 / curv
        dxdt = (xp - xm) / (2.0 * eps)
        log_ev = l0 + math.log(share * h.prior / (hi - lo)) + 0.5 * math.log(2.0 * math.pi * var_t)
        return float(log_ev), x0, p0 + var_t * np.outer(dxdt, dxdt), t_star

    def kept_history(self) -> list:
        """The look-back a committed re-fit leaves (its cfg.impact_lookback last records, as
        `KEPT` placeholders when `look_back` can replay them later)."""
        n = self.cfg.impact_lookback
        # an explanation leaves out at most one record (the outlier or a split frame)
        if n <= len(self._kept.records) - 1:
            return [KEPT] * n
        return self._replay_kept()[-n:] if n > 0 else []

    def look_back(self, history) -> list[Record]:
        """The records of `history` (a re-fit's look-back), the `KEPT` placeholders at its
        start replaced by the committed explanation's records."""
        recs = list(history)
        n = sum(1 for rec in recs if rec is KEPT)
        if n == 0:
            return recs
        if any(rec is KEPT for rec in recs[n:]):
            raise ValueError('the kept records must be the oldest of the look-back')
        kept = self._replay_kept()
        return kept[len(kept) - n:] + recs[n:]

    def _replay_kept(self) -> list[Record]:
        """`_replay` of the committed explanation `_kept` (on its own records and contact) with
        the states before each record."""
        k = self._kept
        state = self._refit, self._contact, self._progress
        self._refit, self._contact, self._progress = k.records, k.contact, None
        try:
            return self._replay(k.jump_cov, k.t_i, skip=k.skip, keep=True, anchored=k.anchored,
                                law=k.law)[3]
        finally:
            self._refit, self._contact, self._progress = state

    def predict_base(self, t: float) -> np.ndarray:
        """State of the re-fit's base (pre-impact) estimate carried to t by eq. (2)."""
        rec = self._refit[0]
        a, b = flight_transition(t - rec.t_before)
        return a @ rec.x_before + b


__all__ = ['DEFAULT_CONTACTS', 'DEFAULT_IMPACTS', 'KEPT', 'ImpactEstimate', 'ImpactHypothesis',
           'ImpactRefit']
