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

The frames cannot tell *when* the impact happened, and that is what bounds the post-impact
normal speed (test_impact_information.py). The robot can: given a `ContactFinder`
(striker_contact.py: the striker face from the joint states by forward kinematics, eqs. 4-5),
the re-fit adds "contact" hypotheses whose impact time has a narrow prior at the time the
pre-impact flight meets the face (ball centre one radius off it) and whose jump is along that
face's normal n (eq. 3). The post-impact line then starts from a known point, the vision-only
hypotheses stay in the mixture (a ball that met the rod or missed the face), and without a
finder the re-fit is the vision-only one.

What the anchor leaves open is the post-impact normal speed to ~5 cm/s after 3 frames (the
velocity turns 0..1 ms after the touch, so the anchor itself is ~2 mm uncertain). Eq. (3)
predicts it: v_n+ = -e v_n- + (1 + e) u_n, from the pre-impact normal speed (known from the
whole pre-impact flight), the face's normal speed u_n at the contact (the joint states' FK)
and the restitution e. The 'contact_e3' hypothesis makes that a Gaussian prior: the jump is
eq. (3)'s linear map of the pre-impact state plus N(0, (sigma_e closing speed)^2) along n
(flight_batch.restitution_jump). The flat-prior contact hypotheses stay next to it, so an e
that is far off loses to them instead of dragging the estimate (test_restitution_prior.py).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from juggler_interfaces.ballistics import GRAVITY, flight_matrices as flight_transition

from . import flight_batch
from .striker_contact import Contact, ContactFinder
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
    # Eq. (3)'s restitution law (contacts only): the normal jump is predicted from the
    # pre-impact state and the face's speed, sigma_axial is replaced by the law's own spread.
    restitution_law: bool = False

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
    return ImpactHypothesis(h.name, tuple(normal), h.sigma_axial, h.sigma_lateral, h.prior).covariance()


@dataclass(frozen=True)
class FilterConfig:
    """Noise and impact parameters of one ball's filter.

    accel_noise_density: q of `process_noise`, m^2/s^3: unmodelled acceleration (spin, drag). 1e-5
        (velocity random walk 3 mm/s per sqrt(s)) matches the simulator, whose balls fly exactly
        by eq. (1): its MJCF sets no air density or viscosity, so MuJoCo applies no drag, and its
        semi-implicit Euler step only offsets the velocity by a constant g h / 2. A flight is then
        one parabola, and with the tangential velocity carried through impacts ('contact_e3')
        the frames of earlier flights count too. One_ball runs, in-flight position RMS: 1e-3
        forgot the start of a flight within ~0.2 s; 1e-4 (8 mm/s per flight) about one flight,
        1.78 mm; 1e-5 1.56 mm; 1e-6 1.55 mm (docs/results.md). Real balls feel drag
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
    contact_hypotheses: jump priors tried when a striker contact is predicted (axis: its normal);
        their priors are out of 1, the vision-only `impact_hypotheses` share what is left.
    contact_duration: the velocity turns up to this long (s) after the predicted touch: a real
        ball is in contact for ~1 ms, and the simulator resolves a contact at the first 1 ms
        physics step after the touch (one_ball run, turn minus predicted touch: 0.03..0.98 ms,
        mean 0.53 ms, docs/results.md). The impact time's prior is uniform over
        [touch - k s_c, touch + contact_duration + k s_c], s_c the touch time's own standard
        deviation (the pre-impact flight's normal position over the closing speed), k =
        contact_time_sigmas.
    contact_time_steps: quadrature points over that window (the posterior over the impact
        time is a grid mixture, so its spread enters the covariance without a Laplace step).
    contact_surface_sigma: error (m) of the face's position along its normal from the joint
        states (encoders, kinematic calibration); the contact anchor's variance adds it.
    restitution: (surface name, e of eq. 3) per surface the 'contact_e3' hypothesis may use
        (the simulator's: paddle 0.8, racket 0.84, wall 0.91; a surface not listed gets none).
    restitution_sigma: standard deviation of the effective e (<= 0: no restitution prior). The
        prior's spread on v_n+ is restitution_sigma x the closing speed. The simulator's
        effective e from a one_ball / wall bag's ground truth, with u_n from the FK as here:
        paddle 0.7990 sd 0.0013, racket 0.8344 sd 0.0042, wall 0.9100 (docs/results.md); 0.01
        covers the racket's offset from its nominal 0.84 and leaves room for a real paddle.
    """

    accel_noise_density: float = 1e-5
    init_velocity_sigma: float = 5.0
    gate_chi2: float = 30.0
    impact_hypotheses: tuple[ImpactHypothesis, ...] = DEFAULT_IMPACTS
    no_impact_prior: float = 0.2
    outlier_prior: float = 0.05
    clutter_density: float = 10.0
    impact_lookback: int = 2
    impact_refit_frames: int = 3
    impact_time_steps: int = 3
    contact_hypotheses: tuple[ImpactHypothesis, ...] = DEFAULT_CONTACTS
    contact_duration: float = 1e-3
    contact_time_sigmas: float = 3.0
    contact_surface_sigma: float = 3e-4
    contact_time_steps: int = 16
    restitution: tuple[tuple[str, float], ...] = (('paddle', 0.8), ('racket', 0.84), ('wall', 0.91))
    restitution_sigma: float = 0.01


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
    b: np.ndarray | None = None  # velocity sensitivity: z = p + b v (None: z = p)


@dataclass(frozen=True)
class _ContactPrior:
    """A predicted striker contact, its time's standard deviation (s), and eq. (3)'s
    restitution there (None: no restitution law for this surface)."""

    contact: Contact
    sigma_t: float
    restitution: float | None = None


@dataclass
class UpdateResult:
    nis: float  # normalised innovation squared against the pre-update prediction
    impact_suspected: bool = False  # this measurement opened (or continued) an impact re-fit
    impact: ImpactEstimate | None = None  # current best impact estimate while re-fitting
    impact_committed: bool = False  # the re-fit ended with this measurement


def _kf_step(
    x: np.ndarray, p: np.ndarray, t: float, t_new: float, z: np.ndarray, r: np.ndarray, q: float,
    b: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Predict by eq. (2) to t_new and update with position z (covariance r).

    b: the measurement's velocity sensitivity (cameras exposed at different times): then
    z = p + b v, H = [I, b] instead of C = [I, 0].
    Returns the updated state, covariance and the log-likelihood of z under the prediction.
    """
    a, tb = flight_transition(t_new - t)
    x = a @ x + tb
    p = a @ p @ a.T + process_noise(t_new - t, q)
    if b is None:
        y = z - x[:3]
        ph = p[:, :3]  # P C^T
        s_inv, s_det = _inv3(p[:3, :3] + r)
    else:
        h = np.hstack([_I3, b])
        y = z - h @ x
        ph = p @ h.T
        s_inv, s_det = _inv3(h @ ph + r)
    k_gain = ph @ s_inv  # P H^T S^-1
    nis = float(y @ s_inv @ y)
    x = x + k_gain @ y
    p = p - k_gain @ ph.T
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
        self._contact: _ContactPrior | None = None  # the striker contact of the current re-fit
        self.impacts: list[ImpactEstimate] = []  # committed impacts, the last 16

    @property
    def refitting(self) -> bool:
        return self._refit is not None

    def predict(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """State and covariance at time t by eq. (2), without changing the filter."""
        return self._carry(self.x, self.p, t - self.t)

    def _carry(self, x: np.ndarray, p: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
        """State x, covariance p carried over s seconds by eq. (2), with the process noise."""
        a, b = flight_transition(s)
        return a @ x + b, a @ p @ a.T + process_noise(s, self.cfg.accel_noise_density)

    def nis(self, t: float, z: np.ndarray, r: np.ndarray, b: np.ndarray | None = None) -> float:
        """Normalised innovation squared of a candidate measurement (for gating/association);
        b: its velocity sensitivity (z = p + b v), None: z = p."""
        x, p = self.predict(t)
        if b is None:
            y = z - x[:3]
            return float(y @ _inv3(p[:3, :3] + r)[0] @ y)
        h = np.hstack([_I3, b])
        y = z - h @ x
        return float(y @ _inv3(h @ p @ h.T + r)[0] @ y)

    def update(self, t: float, z: np.ndarray, r: np.ndarray,
               contact: ContactFinder | None = None, b: np.ndarray | None = None) -> UpdateResult:
        """Apply a position measurement z (covariance r) taken at time t; b: its velocity
        sensitivity (z = p + b v: cameras exposed at different times), None: z = p.

        contact: asked once when an impact re-fit opens, for when the pre-impact flight met a
        striking surface (None: the vision-only re-fit).
        """
        if not t > self.t:
            raise ValueError(f'measurement at t={t:.6f} s is not after the filter time {self.t:.6f} s')
        z = np.asarray(z, dtype=float)
        r = np.asarray(r, dtype=float)
        nis = self.nis(t, z, r, b)
        rec = _Record(t, z, r, self.x, self.p, self.t, b)
        if self._refit is None and (nis <= self.cfg.gate_chi2 or self.n_updates < 3) \
                and not self._contact_before(t, z, r, contact):
            self.x, self.p, _ = _kf_step(self.x, self.p, self.t, t, z, r, self.cfg.accel_noise_density, b)
            self.t = t
            self.n_updates += 1
            self._history.append(rec)
            return UpdateResult(nis)
        if self._refit is None:
            # Impact suspected: re-fit from before the last few (possibly post-impact) measurements.
            self._refit = list(self._history)
            self._n_after_flag = 0
            self._contact = None
        self._refit.append(rec)
        self._n_after_flag += 1
        self.n_updates += 1
        if self._n_after_flag == 1 and contact is not None:
            self._contact = self._find_contact(contact)
        impact = self._refit_impact()
        done = self._n_after_flag > self.cfg.impact_refit_frames
        if done:
            if impact.hypothesis not in ('none', 'outlier'):
                self.impacts = (self.impacts + [impact])[-16:]
            # A later impact's look-back must start from re-fitted (post-impact) states.
            self._history = deque(self._map_kept, maxlen=self.cfg.impact_lookback)
            self._refit = None
        return UpdateResult(nis, True, impact, done)

    def _restitution(self, c: Contact | None) -> float | None:
        """Eq. (3)'s e for the surface of contact c (None: no contact, or no law for it)."""
        if c is None or self.cfg.restitution_sigma <= 0.0:
            return None
        return dict(self.cfg.restitution).get(c.surface)

    def _turned(self, c: Contact, e: float) -> tuple[float, np.ndarray, np.ndarray]:
        """Eq. (3) at contact c: (turn time, state and covariance just after the turn).

        The velocity turns uniformly over [touch, touch + contact_duration] (the simulator's
        first physics step after the touch): taken at the window's mean, not before the last
        measurement, with the law's spread along n ((restitution_sigma x closing speed)^2) and
        the turn time's variance x dv dv^T on the position (a later turn leaves the ball on the
        pre-impact flight for longer: d position / d t_turn = -dv).
        """
        t_turn = max(c.time + 0.5 * self.cfg.contact_duration, self.t)
        x_c, p_c = self.predict(t_turn)
        xs, ps = self._eq3(x_c[None], p_c[None], c, e)
        dv = xs[0, 3:] - x_c[3:]
        p_after = ps[0].copy()
        p_after[:3, :3] += (self.cfg.contact_duration**2 / 12.0) * np.outer(dv, dv)
        return t_turn, xs[0], p_after

    def predict_through(self, t: float, finder: ContactFinder | None = None,
                        horizon: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """`predict`, with eq. (3)'s jump where the flight meets a striking surface on the way.

        The latency correction carries a state from its last frame (vision_delay and up to a
        frame old) to the time it is for; across an impact eq. (2) alone carries the ball on
        through the paddle, the whole jump off, until a post-impact frame is in (one_ball run:
        28 ms median). The joint states (extrapolated up to `horizon` s past the newest,
        `JointHistory.span_ahead`) say when the flight meets the face, and eq. (3) with the
        surface's restitution and the face's normal speed gives the velocity after (`_turned`).
        The first contact only, and not during a re-fit (the frames are deciding the impact).
        A contact back to contact_duration before the last frame counts: a frame that close
        after the touch may still show the ball before its turn.
        """
        x, p = self.predict(t)
        if finder is None or self._refit is not None or not t > self.t:
            return x, p
        c = finder.first_contact(self.x, self.t, self.t - self.cfg.contact_duration, t, horizon)
        e = self._restitution(c)
        if e is None:
            return x, p
        t_turn, x_after, p_after = self._turned(c, e)
        return self._carry(x_after, p_after, t - t_turn) if t_turn < t else (x, p)

    def _contact_before(self, t: float, z: np.ndarray, r: np.ndarray,
                        finder: ContactFinder | None) -> bool:
        """Should frame (t, z) open an impact re-fit although its innovation is inside the gate?

        A frame exposed just after an impact shows the ball only (jump x delay) off the
        pre-impact parabola: 1 ms after a 6.5 m/s paddle jump that is 6.5 mm, inside the gate,
        and the frame would be taken as flight (its state off by the whole jump until the next
        frame flags). When the joint states put a contact with a surface of known restitution
        between the last frame and this one, the frame is compared with both predictions, the
        flight carried on and eq. (3)'s jump at the turn (`_turned`), and opens the re-fit if
        the jump has the larger likelihood. A face that is not where the ball turned thus does
        not open a re-fit long before the real impact (the re-fit looks for the impact time
        before the frame that opened it).
        """
        if finder is None or self.n_updates < 3:
            return False
        c = finder.first_contact(self.x, self.t, self.t, t)
        e = self._restitution(c)
        if e is None:
            return False
        t_turn, x_after, p_after = self._turned(c, e)
        if t_turn >= t:
            return False
        x_jump, p_jump = self._carry(x_after, p_after, t - t_turn)
        x_on, p_on = self.predict(t)

        def log_density(d: np.ndarray, s: np.ndarray) -> float:
            s_inv, det = _inv3(s)
            return -0.5 * (float(d @ s_inv @ d) + math.log(det))

        return (log_density(z - x_jump[:3], p_jump[:3, :3] + r)
                > log_density(z - x_on[:3], p_on[:3, :3] + r))

    def _anchor(self, t_i: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The contact's plane measurement for impact times t_i: (n, targets of n . b, variance).

        When the velocity turns, the ball centre is one radius off the face minus how far the
        gap has closed since the touch: closing speed x delay, delay uniform on
        [0, contact_duration] (mean and variance of that uniform; eq. 3's impact is where the
        pre- and post-impact flights meet). The face moves with its normal speed meanwhile.
        """
        cfg, c = self.cfg, self._contact.contact
        closing_len = c.closing_speed * cfg.contact_duration
        target = (float(c.normal @ c.position) + c.surface_speed * (t_i - c.time) - 0.5 * closing_len)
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
                x, p, _ = _kf_step(x, p, t, rec.t, rec.z, rec.r, self.cfg.accel_noise_density, rec.b)
                t = rec.t
            c = finder.first_contact(x, t, t, hi) or c
        if c is None or not c.closing_speed > 0.0:
            return None
        p_pos = self._carry(x, p, c.time - t)[1][:3, :3]
        sigma_t = math.sqrt(float(c.normal @ p_pos @ c.normal)) / c.closing_speed
        return _ContactPrior(c, sigma_t, self._restitution(c))

    def _eq3(self, x: np.ndarray, p: np.ndarray, c: Contact, e: float) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (3) at contact c with restitution e on candidates (K, 6) / (K, 6, 6); the law's
        own spread on v_n+ is restitution_sigma x the closing speed."""
        return flight_batch.restitution_jump(x, p, c.normal, e, c.surface_speed,
                                             (self.cfg.restitution_sigma * c.closing_speed) ** 2)

    def _law_jump(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (3) with the contact's restitution and face speed on candidates (K, 6) / (K, 6, 6)."""
        return self._eq3(x, p, self._contact.contact, self._contact.restitution)

    def _replay(self, jump_cov: np.ndarray | None, t_i: float, skip: int = -1, keep: bool = False,
                anchored: bool = False, law: bool = False):
        """Run the buffered measurements from the base state, adding jump_cov to the velocity
        covariance at t_i (None: no jump) and leaving out record `skip`; anchored: the contact's
        plane measurement at t_i first (`_anchor`); law: eq. (3)'s map before the jump (`_law_jump`).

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
                if anchored:
                    n, target, var = self._anchor(np.array([t_i]))
                    xs, ps, ll = flight_batch.plane_update(x[None], p[None], n, target, var)
                    x, p, total = xs[0], ps[0], total + float(ll[0])
                if law:
                    xs, ps = self._law_jump(x[None], p[None])
                    x, p = xs[0], ps[0]
                p = p.copy()
                p[3:, 3:] += jump_cov
                t, jumped = t_i, True
            if k == skip:
                continue
            if keep:
                kept.append(_Record(rec.t, rec.z, rec.r, x, p, t, rec.b))
            x, p, ll = _kf_step(x, p, t, rec.t, rec.z, rec.r, q, rec.b)
            t = rec.t
            total += ll
        return total, x, p, kept

    def _replay_batch(self, jump_covs: np.ndarray, t_is: np.ndarray, anchored: np.ndarray | None = None,
                      law: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`_replay` for K (jump covariance (K, 3, 3), impact time (K,), anchored (K,) bool,
        law (K,) bool) candidates at once.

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
                if anchored is not None and (now & anchored).any():
                    at = anchored[now]
                    n, target, var = self._anchor(t_is[now][at])
                    xj[at], pj[at], ll = flight_batch.plane_update(xj[at], pj[at], n, target, var)
                    total[np.flatnonzero(now)[at]] += ll
                if law is not None and (now & law).any():
                    lw = law[now]
                    xj[lw], pj[lw] = self._law_jump(xj[lw], pj[lw])
                pj[:, 3:, 3:] += jump_covs[now]
                x[now], p[now], t[now], jumped[now] = xj, pj, t_is[now], True
            x, p = flight_batch.predict(x, p, rec.t - t, q)
            x, p, ll = flight_batch.update(x, p, rec.z, rec.r, rec.b)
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

        A predicted striker contact (self._contact) adds the contact hypotheses: impact time
        uniform over the contact duration (widened by the contact time's uncertainty), integrated on a grid of
        cfg.contact_time_steps points; jump along the contact normal (eq. 3). They take
        their priors' share of the impact probability, the vision-only hypotheses the rest.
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
        covs = {h.name: h.covariance() for h in cfg.impact_hypotheses}
        grid = lo + (np.arange(n) + 0.5) * width
        # Candidate batches: (hypothesis, its covariance, its impact-time grid, log prior per point).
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
        lls, xs, ps = self._replay_batch(
            np.concatenate([np.repeat(cv[None], len(g), axis=0) for _, cv, g, _ in batches]),
            np.concatenate([g for _, _, g, _ in batches]),
            np.concatenate([np.full(len(g), ':' in name) for name, _, g, _ in batches]),
            np.concatenate([np.full(len(g), name in laws) for name, _, g, _ in batches]) if laws else None)
        k = 0
        for name, _, g, log_w in batches:
            for j in range(len(g)):
                cands.append((float(lls[k]) + log_w, xs[k], ps[k], name, float(g[j])))
                k += 1
        best = 2 + int(np.argmax([c[0] for c in cands[2:]]))
        best_name = cands[best][3]
        if best_name in {h.name for h in cfg.impact_hypotheses}:
            self._laplace(cands, best, lo, hi, width, vision_share)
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
            kept = self._replay(covs[map_name], t_map, keep=True, anchored=':' in map_name,
                                law=map_name in laws)[3]
        self._map_kept = kept[-cfg.impact_lookback :]
        self.x, self.p, self.t = x_mean, 0.5 * (p_mean + p_mean.T), recs[-1].t
        v_before = None
        if map_name not in ('none', 'outlier'):
            v_before = self.predict_base(t_map)[3:]
        return ImpactEstimate(t_map, map_name, probs[map_name], v_before, x_mean[3:].copy())

    def _laplace(self, cands: list, best: int, lo: float, hi: float, width: float, share: float) -> None:
        """Replace the best vision-only hypothesis' grid by its refined peak (Laplace's method).

        Maximise, then integrate when the peak is narrower than a grid cell (the usual case
        from 2 post-impact frames on). The velocity depends strongly on the impact time, so its
        uncertainty must enter the covariance: P + var_t (dx/dt)(dx/dt)^T. Without it the
        filter is overconfident in v_z.
        """
        h = next(h for h in self.cfg.impact_hypotheses if h.name == cands[best][3])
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
            log_ev = l0 + math.log(share * h.prior / (hi - lo)) + 0.5 * math.log(2.0 * math.pi * var_t)
            cands[:] = [c for c in cands if c[3] != h.name]
            cands.append((log_ev, x0, p0 + var_t * np.outer(dxdt, dxdt), h.name, t_star))

    def predict_base(self, t: float) -> np.ndarray:
        """State of the re-fit's base (pre-impact) estimate carried to t by eq. (2)."""
        rec = self._refit[0]
        a, b = flight_transition(t - rec.t_before)
        return a @ rec.x_before + b
