"""One ball's linear observer: a Kalman filter on the flight model, with impact re-fitting.

Rizzi & Koditschek 1992, sec. 2.1 and 2.3: in flight the ball obeys eq. (1), b'' = a'' =
(0, 0, -gamma), sampled as eq. (2),

    w_{j+1} = A_s w_j + a_s,   A_s = [[I, sI], [0, I]],   a_s = [s^2/2 a''; s a''],   b_j = C w_j,

with C = [I, 0]. (A_s, C) is observable, so a linear observer recovers [p; v] from triangulated
positions. The Kalman filter is that observer with gains from stated noise: white acceleration
noise of spectral density q (drag, spin and model error) and the triangulation covariance R of
each measurement. Its state is kept at the time of the last measurement; `predict` carries it to
any requested time by eq. (2) with s = t - t_meas (the paper's latency correction: measurements
are stamped with the exposure time, outputs with the time they are for).

At an impact (eq. 3: b'_dot = b_dot + (1 + alpha) n n^T (v - b_dot)) the velocity jumps and the
model breaks. The jump shows as an innovation outside the chi-square gate. The filter then
re-fits: from its state just before the impact it replays the last few measurements, inserting a
velocity jump Delta with a Gaussian prior at an unknown impact time t_i, and picks the (impact
hypothesis, t_i) of largest marginal likelihood. Eq. (3) changes only the velocity component
along the contact normal n, so a hypothesis "Delta along a known axis" (a horizontal paddle:
z) keeps the tangential velocity from the whole pre-impact flight. That is what makes the
post-impact velocity good within a few frames: the stereo depth axis is ~7x noisier than the
image axes, and three frames of it alone give the depth velocity only to ~0.15 m/s.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from juggler_interfaces.ballistics import GRAVITY, flight_matrices as flight_transition

from . import flight_batch
from .triangulation import inv3 as _inv3

ACCEL = np.array([0.0, 0.0, -GRAVITY])
LOG_2PI = math.log(2.0 * math.pi)


_I3 = np.eye(3)
# process_noise = q (s^3/3 Q3 + s^2/2 Q2 + s Q1): constant patterns, so no np.block per call.
_Q3 = np.kron(np.array([[1.0, 0.0], [0.0, 0.0]]), _I3)
_Q2 = np.kron(np.array([[0.0, 1.0], [1.0, 0.0]]), _I3)
_Q1 = np.kron(np.array([[0.0, 0.0], [0.0, 1.0]]), _I3)


def process_noise(s: float, q: float) -> np.ndarray:
    """Covariance gained over |s| from white acceleration noise of density q (m^2/s^3).

    Discretisation of eq. (1) with b'' = a'' + w, E[w w^T] = q I delta(t):
    Q = q [[s^3/3 I, s^2/2 I], [s^2/2 I, s I]].
    """
    s = abs(s)
    return (q * s**3 / 3.0) * _Q3 + (q * s * s / 2.0) * _Q2 + (q * s) * _Q1


@dataclass(frozen=True)
class ImpactHypothesis:
    """Prior on the velocity jump Delta at an impact: N(0, sigma_axial^2 a a^T + sigma_lateral^2 (I - a a^T)).

    axis None means isotropic (sigma_axial everywhere). prior is the hypothesis' prior probability.
    """

    name: str
    axis: tuple[float, float, float] | None
    sigma_axial: float
    sigma_lateral: float
    prior: float

    def covariance(self) -> np.ndarray:
        if self.axis is None:
            return self.sigma_axial**2 * np.eye(3)
        a = np.asarray(self.axis, dtype=float)
        a = a / np.linalg.norm(a)
        aa = np.outer(a, a)
        return self.sigma_axial**2 * aa + self.sigma_lateral**2 * (np.eye(3) - aa)


# Defaults for paddle juggling (eq. 3 with a near-horizontal paddle: Delta along z). "tilted"
# covers a paddle a few degrees off horizontal (the mirror law tilts it to steer), "general" any
# impact (arm, wall, racket). A wall juggle adds ImpactHypothesis('wall', (1, 0, 0), ...).
DEFAULT_IMPACTS = (
    ImpactHypothesis('paddle', (0.0, 0.0, 1.0), 10.0, 0.02, 0.4),
    ImpactHypothesis('tilted', (0.0, 0.0, 1.0), 10.0, 0.5, 0.3),
    ImpactHypothesis('general', None, 10.0, 10.0, 0.3),
)


@dataclass(frozen=True)
class FilterConfig:
    """Noise and impact parameters of one ball's filter.

    accel_noise_density: q of `process_noise`, m^2/s^3: unmodelled acceleration (spin, drag). 1e-4
        (velocity random walk 1 cm/s per sqrt(s)) matches the simulator, whose balls fly exactly
        by eq. (1): its MJCF sets no air density or viscosity, so MuJoCo applies no drag, and its
        semi-implicit Euler step only offsets the velocity by a constant g h / 2. A flight is then
        one parabola and the whole flight's frames should count; 1e-3 forgot the start of a flight
        within ~0.2 s and cost 0.2 mm / 0.1 cm/s in flight (docs/results.md). Real balls feel drag
        (a ping-pong ball at 3 m/s decelerates ~1 m/s^2, which eq. 1 leaves out): a hardware
        scenario must raise this (ball_observer's `process_noise`) or model the drag.
    init_velocity_sigma: velocity prior of a new track, m/s (a juggled ball stays below ~8 m/s).
    gate_chi2: normalised-innovation threshold that opens an impact re-fit (3 dof: p = 1.4e-6 of a
        false alarm per frame; impacts give hundreds, and a late one is caught by the look-back).
    impact_hypotheses: velocity-jump priors tried at an impact.
    no_impact_prior: prior probability that a flagged innovation was noise (no jump at all).
    outlier_prior, clutter_density: prior probability that the flagged measurement was spurious,
        and its density (1/m^3, uniform over the association volume) under that hypothesis.
    impact_lookback: measurements before the flagged one that may already be post-impact (an
        impact just before an exposure moves the ball too little to flag that frame).
    impact_refit_frames: measurements after the flagged one over which the impact is re-fitted;
        afterwards the filter runs on as a plain Kalman filter from the re-fitted state.
    impact_time_steps: grid points per frame interval for the impact time (then one cell refined).
    """

    accel_noise_density: float = 1e-4
    init_velocity_sigma: float = 5.0
    gate_chi2: float = 30.0
    impact_hypotheses: tuple[ImpactHypothesis, ...] = DEFAULT_IMPACTS
    no_impact_prior: float = 0.2
    outlier_prior: float = 0.05
    clutter_density: float = 10.0
    impact_lookback: int = 2
    impact_refit_frames: int = 3
    impact_time_steps: int = 3


@dataclass(frozen=True)
class ImpactEstimate:
    """Result of an impact re-fit: the most probable explanation and the collapsed state."""

    time: float  # most probable impact time (nan for 'none' / 'outlier')
    hypothesis: str  # most probable: 'none', 'outlier' or an ImpactHypothesis name
    probability: float  # posterior probability of that hypothesis
    velocity_before: np.ndarray | None
    velocity_after: np.ndarray


@dataclass
class _Record:
    """A measurement and the filter state (at its own time) just before it was applied."""

    t: float
    z: np.ndarray
    r: np.ndarray
    x_before: np.ndarray
    p_before: np.ndarray
    t_before: float


@dataclass
class UpdateResult:
    nis: float  # normalised innovation squared against the pre-update prediction
    impact_suspected: bool = False  # this measurement opened (or continued) an impact re-fit
    impact: ImpactEstimate | None = None  # current best impact estimate while re-fitting
    impact_committed: bool = False  # the re-fit ended with this measurement


def _kf_step(
    x: np.ndarray, p: np.ndarray, t: float, t_new: float, z: np.ndarray, r: np.ndarray, q: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Predict by eq. (2) to t_new and update with position z (covariance r).

    Returns the updated state, covariance and the log-likelihood of z under the prediction.
    """
    a, b = flight_transition(t_new - t)
    x = a @ x + b
    p = a @ p @ a.T + process_noise(t_new - t, q)
    y = z - x[:3]
    s_inv, s_det = _inv3(p[:3, :3] + r)
    k_gain = p[:, :3] @ s_inv  # P C^T S^-1
    nis = float(y @ s_inv @ y)
    x = x + k_gain @ y
    p = p - k_gain @ p[:3, :]
    p = 0.5 * (p + p.T)
    loglik = -0.5 * (nis + math.log(s_det) + 3 * LOG_2PI)
    return x, p, loglik


class BallFilter:
    """Kalman filter on eq. (2) for one ball, state [p; v] in the world frame."""

    def __init__(self, t: float, z: np.ndarray, r: np.ndarray, cfg: FilterConfig = FilterConfig()) -> None:
        self.cfg = cfg
        self.t = float(t)
        self.x = np.concatenate([np.asarray(z, dtype=float), np.zeros(3)])
        self.p = np.zeros((6, 6))
        self.p[:3, :3] = r
        self.p[3:, 3:] = cfg.init_velocity_sigma**2 * np.eye(3)
        self.n_updates = 1
        self._history: deque[_Record] = deque(maxlen=cfg.impact_lookback)
        self._refit: list[_Record] | None = None  # records replayed in an impact re-fit
        self._n_after_flag = 0
        self._map_kept: list[_Record] = []
        self.impacts: list[ImpactEstimate] = []  # committed impacts, the last 16

    @property
    def refitting(self) -> bool:
        return self._refit is not None

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """State and covariance at time t by eq. (2), without changing the filter."""
        a, b = flight_transition(t - self.t)
        return a @ self.x + b, a @ self.p @ a.T + process_noise(t - self.t, self.cfg.accel_noise_density)

    def nis(self, t: float, z: np.ndarray, r: np.ndarray) -> float:
        """Normalised innovation squared of a candidate measurement (for gating/association)."""
        x, p = self.predict(t)
        y = z - x[:3]
        return float(y @ _inv3(p[:3, :3] + r)[0] @ y)

    def update(self, t: float, z: np.ndarray, r: np.ndarray) -> UpdateResult:
        if not t > self.t:
            raise ValueError(f'measurement at t={t:.6f} s is not after the filter time {self.t:.6f} s')
        z = np.asarray(z, dtype=float)
        r = np.asarray(r, dtype=float)
        nis = self.nis(t, z, r)
        rec = _Record(t, z, r, self.x, self.p, self.t)
        if self._refit is None and (nis <= self.cfg.gate_chi2 or self.n_updates < 3):
            self.x, self.p, _ = _kf_step(self.x, self.p, self.t, t, z, r, self.cfg.accel_noise_density)
            self.t = t
            self.n_updates += 1
            self._history.append(rec)
            return UpdateResult(nis)
        if self._refit is None:
            # Impact suspected: re-fit from before the last few (possibly post-impact) measurements.
            self._refit = list(self._history)
            self._n_after_flag = 0
        self._refit.append(rec)
        self._n_after_flag += 1
        self.n_updates += 1
        impact = self._refit_impact()
        done = self._n_after_flag > self.cfg.impact_refit_frames
        if done:
            if impact.hypothesis not in ('none', 'outlier'):
                self.impacts = (self.impacts + [impact])[-16:]
            # A later impact's look-back must start from re-fitted (post-impact) states.
            self._history = deque(self._map_kept, maxlen=self.cfg.impact_lookback)
            self._refit = None
        return UpdateResult(nis, True, impact, done)

    def _replay(self, jump_cov: np.ndarray | None, t_i: float, skip: int = -1, keep: bool = False):
        """Run the buffered measurements from the base state, adding jump_cov to the velocity
        covariance at t_i (None: no jump) and leaving out record `skip`.

        Returns (log-likelihood of the used measurements, x, p, kept records).
        """
        q = self.cfg.accel_noise_density
        recs = self._refit
        x, p, t = recs[0].x_before, recs[0].p_before, recs[0].t_before
        total, jumped, kept = 0.0, jump_cov is None, []
        for k, rec in enumerate(recs):
            if not jumped and rec.t > t_i:
                # Eq. (2) to the impact, then the velocity jump of eq. (3) with unknown n, alpha, v.
                a, b = flight_transition(t_i - t)
                x = a @ x + b
                p = a @ p @ a.T + process_noise(t_i - t, q)
                p[3:, 3:] += jump_cov
                t, jumped = t_i, True
            if k == skip:
                continue
            if keep:
                kept.append(_Record(rec.t, rec.z, rec.r, x, p, t))
            x, p, ll = _kf_step(x, p, t, rec.t, rec.z, rec.r, q)
            t = rec.t
            total += ll
        return total, x, p, kept

    def _replay_batch(self, jump_covs: np.ndarray, t_is: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`_replay` for K (jump covariance (K, 3, 3), impact time (K,)) candidates at once.

        Returns (log-likelihoods (K,), states (K, 6), covariances (K, 6, 6)); see flight_batch.
        """
        q = self.cfg.accel_noise_density
        recs = self._refit
        k = len(t_is)
        x = np.repeat(recs[0].x_before[None, :], k, axis=0)
        p = np.repeat(recs[0].p_before[None, :, :], k, axis=0)
        t = np.full(k, recs[0].t_before)
        jumped = np.zeros(k, dtype=bool)
        total = np.zeros(k)
        for rec in recs:
            now = ~jumped & (rec.t > t_is)
            if now.any():
                # Eq. (2) to the impact (position continuous), then eq. (3)'s velocity jump.
                xj, pj = flight_batch.predict(x[now], p[now], t_is[now] - t[now], q)
                pj[:, 3:, 3:] += jump_covs[now]
                x[now], p[now], t[now], jumped[now] = xj, pj, t_is[now], True
            x, p = flight_batch.predict(x, p, rec.t - t, q)
            x, p, ll = flight_batch.update(x, p, rec.z, rec.r)
            t[:] = rec.t
            total += ll
        return total, x, p

    def _peak_time(self, cov: np.ndarray, a: float, b: float, points: int = 9, levels: int = 4) -> float:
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

    def _refit_impact(self) -> ImpactEstimate:
        """Bayesian model average over {no impact, outlier, impact hypothesis x impact time}.

        Every candidate explains the same buffered measurements, so their log-likelihoods (the
        marginal likelihoods of linear-Gaussian models) are comparable. The impact time has a
        uniform prior between the base state and the first flagged measurement and is integrated
        on a grid, the best hypothesis' peak by Laplace's method. The filter takes the moment-matched mixture: with one
        post-impact frame the impact time is unknown and the covariance says so.

        Position continuity at the impact (the replay carries the pre-impact state to t_i and
        only the velocity jumps) constrains the impact time, not the post-impact normal speed:
        any post-impact line meets the pre-impact parabola somewhere, so t_i moves with it
        (test_impact_information.py shows the normal-speed error equals a free fit's).
        """
        cfg, recs = self.cfg, self._refit
        i_flag = len(recs) - self._n_after_flag
        lo, hi = recs[0].t_before, recs[i_flag].t
        # candidates: (log weight, x, p, name, t_i)
        cands = []
        ll, x, p, _ = self._replay(None, math.inf)
        cands.append((ll + math.log(cfg.no_impact_prior), x, p, 'none', math.nan))
        ll, x, p, _ = self._replay(None, math.inf, skip=i_flag)
        cands.append((ll + math.log(cfg.outlier_prior * cfg.clutter_density), x, p, 'outlier', math.nan))
        n = cfg.impact_time_steps * (i_flag + 1)
        width = (hi - lo) / n
        covs = [h.covariance() for h in cfg.impact_hypotheses]
        grid = lo + (np.arange(n) + 0.5) * width
        lls, xs, ps = self._replay_batch(np.repeat(np.array(covs), n, axis=0), np.tile(grid, len(covs)))
        for i, h in enumerate(cfg.impact_hypotheses):
            log_w = math.log(h.prior / n)  # uniform prior on t_i, one cell of n
            for j in range(n):
                c = i * n + j
                cands.append((float(lls[c]) + log_w, xs[c], ps[c], h.name, float(grid[j])))
        best = 2 + int(np.argmax([c[0] for c in cands[2:]]))
        # The best hypothesis' impact time: maximise, then integrate by Laplace's method when
        # the peak is narrower than a grid cell (the usual case from 2 post-impact frames on).
        # The velocity depends strongly on the impact time, so its uncertainty must enter the
        # covariance: P + var_t (dx/dt)(dx/dt)^T. Without it the filter is overconfident in v_z.
        h = next(h for h in cfg.impact_hypotheses if h.name == cands[best][3])
        cov = h.covariance()
        t_c = cands[best][4]
        t_star = self._peak_time(cov, max(lo, t_c - width), min(hi, t_c + width))
        eps = min(2e-4, 0.25 * width)
        (l0, lm, lp), (x0, xm, xp), (p0, _, _) = self._replay_batch(
            np.repeat(cov[None], 3, axis=0), np.array([t_star, t_star - eps, t_star + eps]))
        curv = (2.0 * l0 - lm - lp) / eps**2
        if curv > 0.0 and curv * (0.5 * width) ** 2 > 1.0:
            var_t = 1.0 / curv
            dxdt = (xp - xm) / (2.0 * eps)
            log_ev = l0 + math.log(h.prior / (hi - lo)) + 0.5 * math.log(2.0 * math.pi * var_t)
            cands = [c for c in cands if c[3] != h.name]
            cands.append((log_ev, x0, p0 + var_t * np.outer(dxdt, dxdt), h.name, t_star))
        log_ws = np.array([c[0] for c in cands])
        w = np.exp(log_ws - log_ws.max())
        w /= w.sum()
        xs = np.array([c[1] for c in cands])
        x_mean = w @ xs
        dx = xs - x_mean
        p_mean = np.einsum('k,kij->ij', w, np.array([c[2] for c in cands])) + (dx.T * w) @ dx
        names = [c[3] for c in cands]
        probs = {nm: float(w[[k for k, q in enumerate(names) if q == nm]].sum()) for nm in set(names)}
        map_name = max(probs, key=probs.get)
        i_map = int(np.argmax(np.where([q == map_name for q in names], w, -1.0)))
        t_map = cands[i_map][4]
        # The records of the most probable explanation seed the next impact's look-back.
        if map_name == 'none':
            kept = self._replay(None, math.inf, keep=True)[3]
        elif map_name == 'outlier':
            kept = self._replay(None, math.inf, skip=i_flag, keep=True)[3]
        else:
            kept = self._replay(next(h for h in cfg.impact_hypotheses if h.name == map_name).covariance(), t_map, keep=True)[3]
        self._map_kept = kept[-cfg.impact_lookback :]
        self.x, self.p, self.t = x_mean, 0.5 * (p_mean + p_mean.T), recs[-1].t
        v_before = None
        if map_name not in ('none', 'outlier'):
            v_before = self.predict_base(t_map)[3:]
        return ImpactEstimate(t_map, map_name, probs[map_name], v_before, x_mean[3:].copy())

    def predict_base(self, t: float) -> np.ndarray:
        """State of the re-fit's base (pre-impact) estimate carried to t by eq. (2)."""
        rec = self._refit[0]
        a, b = flight_transition(t - rec.t_before)
        return a @ rec.x_before + b
