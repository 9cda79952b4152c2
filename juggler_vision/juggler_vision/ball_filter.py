"""One ball's linear observer: a Kalman filter on the flight model, with impact re-fitting.

This module is the filter and its configuration; the Kalman steps are kalman_flight.py (one
state) and flight_batch.py (candidates), the impact re-fit impact_refit.py.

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
from dataclasses import dataclass

import numpy as np

from . import flight_batch
from .impact_refit import (  # noqa: F401  (re-exported: the filter's configuration)
    DEFAULT_CONTACTS,
    DEFAULT_IMPACTS,
    ImpactEstimate,
    ImpactHypothesis,
    ImpactRefit,
    _ContactPrior,
)
from .kalman_flight import (  # noqa: F401  (re-exported)
    _I3,
    ACCEL,
    GRAVITY,
    Record,
    carry_many,
    flight_transition,
    kf_step,
    process_noise,
)
from .striker_contact import Contact, ContactFinder
from .triangulation import inv3 as _inv3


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


@dataclass
class UpdateResult:
    nis: float  # normalised innovation squared against the pre-update prediction
    impact_suspected: bool = False  # this measurement opened (or continued) an impact re-fit
    impact: ImpactEstimate | None = None  # current best impact estimate while re-fitting
    impact_committed: bool = False  # the re-fit ended with this measurement
    in_contact: bool = False  # left out: exposed across or within a predicted contact


class BallFilter(ImpactRefit):
    """Kalman filter on eq. (2) for one ball, state [p; v] in the world frame.

    The impact re-fit (opened by `update`) is the ImpactRefit half (impact_refit.py).
    """

    def __init__(
        self, t: float, z: np.ndarray, r: np.ndarray, cfg: FilterConfig = FilterConfig()
    ) -> None:
        self.cfg = cfg
        self.t = float(t)
        self.x = np.concatenate([np.asarray(z, dtype=float), np.zeros(3)])
        self.p = np.zeros((6, 6))
        self.p[:3, :3] = r
        self.p[3:, 3:] = cfg.init_velocity_sigma**2 * np.eye(3)
        self.n_updates = 1
        self._history: deque[Record] = deque(maxlen=cfg.impact_lookback)
        self._refit: list[Record] | None = None  # records replayed in an impact re-fit
        self._n_after_flag = 0
        self._kept = None  # the last committed re-fit's explanation (impact_refit._KeptReplay)
        self._contact: _ContactPrior | None = None  # the striker contact of the current re-fit
        self._progress = None  # the current re-fit's replays so far (impact_refit._Progress)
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
               contact: ContactFinder | None = None, b: np.ndarray | None = None,
               exposures: tuple[float, float] | None = None) -> UpdateResult:
        """Apply a position measurement z (covariance r) taken at time t; b: its velocity
        sensitivity (z = p + b v: cameras exposed at different times), None: z = p;
        exposures: the (left, right) exposure times b is for (None: both at t). An impact
        re-fit needs them for an impact between the two exposures (a split frame, modelled in
        impact_refit; b alone would fit the two images to one flight).

        contact: asked once when an impact re-fit opens, for when the pre-impact flight met a
        striking surface (None: the vision-only re-fit).
        """
        if not t > self.t:
            raise ValueError(
                f"measurement at t={t:.6f} s is not after the filter time {self.t:.6f} s"
            )
        z = np.asarray(z, dtype=float)
        r = np.asarray(r, dtype=float)
        nis = self.nis(t, z, r, b)
        if exposures is not None and (b is None or exposures[0] == exposures[1]):
            exposures = None  # one exposure time: nothing to split
        if self._refit is None and self._in_contact(t, exposures, contact):
            return UpdateResult(nis, in_contact=True)
        rec = Record(t, z, r, self.x, self.p, self.t, b,
                     None if exposures is None else (float(exposures[0]), float(exposures[1])))
        if self._refit is None and (nis <= self.cfg.gate_chi2 or self.n_updates < 3) \
                and not self._contact_before(t, z, r, contact):
            self.x, self.p, _ = kf_step(
                self.x, self.p, self.t, t, z, r, self.cfg.accel_noise_density, b
            )
            self.t = t
            self.n_updates += 1
            self._history.append(rec)
            return UpdateResult(nis)
        if self._refit is None:
            # Impact suspected: re-fit from before the last few (possibly post-impact) measurements.
            self._refit = self.look_back(self._history)
            self._n_after_flag = 0
            self._contact = None
        self._refit.append(rec)
        self._n_after_flag += 1
        self.n_updates += 1
        if self._n_after_flag == 1 and contact is not None:
            self._contact = self._find_contact(contact)
        done = self._n_after_flag > self.cfg.impact_refit_frames
        impact = self._refit_impact(keep=done)
        if done:
            if impact.hypothesis not in ('none', 'outlier'):
                self.impacts = (self.impacts + [impact])[-16:]
            # A later impact's look-back must start from re-fitted (post-impact) states.
            self._history = deque(self.kept_history(), maxlen=self.cfg.impact_lookback)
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
        """`predict`, with eq. (3)'s jump where the flight meets a striking surface on the way
        (`predict_over` at the one time t)."""
        xs, ps = self.predict_over(np.array([float(t)]), finder, horizon)
        return xs[0], ps[0]

    def predict_over(self, ts: np.ndarray, finder: ContactFinder | None = None,
                     horizon: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """States (K, 6) and covariances (K, 6, 6) at the times ts (K,) by eq. (2), each with
        eq. (3)'s jump where the flight meets a striking surface before it.

        The latency correction carries a state from its last frame (vision_delay and up to a
        frame old) to the time it is for; across an impact eq. (2) alone carries the ball on
        through the paddle, the whole jump off, until a post-impact frame is in (one_ball run:
        28 ms median). The joint states (extrapolated up to `horizon` s past the newest,
        `JointHistory.span_ahead`) say when the flight meets the face, and eq. (3) with the
        surface's restitution and the face's normal speed gives the velocity after (`_turned`).
        The first contact only, and not during a re-fit (the frames are deciding the impact).
        A contact back to contact_duration before the last frame counts: a frame that close
        after the touch may still show the ball before its turn.

        A burst of ticks (the filter unchanged between them) shares the work: one contact search
        for all of them (`ContactSearch`), eq. (3) once per contact, eq. (2) on the batch
        (`carry_many`); each row has the numbers `predict_through` gives at that time alone.
        """
        xs, ps = self._carry_over(self.x, self.p, ts - self.t)
        if finder is None or self._refit is not None:
            return xs, ps
        search = None
        jumps: dict[int, tuple[float, np.ndarray, np.ndarray, list[int]]] = {}  # by id(contact)
        contacts = []  # keeps each contact (and so its id) alive while jumps is keyed by it
        for k, t in enumerate(ts.tolist()):
            if not t > self.t:
                continue
            if search is None:
                search = finder.contact_search(self.x, self.t, self.t - self.cfg.contact_duration,
                                               horizon)
            c = search.first(t)
            e = self._restitution(c)
            if e is None:
                continue
            if id(c) not in jumps:
                contacts.append(c)
                jumps[id(c)] = (*self._turned(c, e), [])
            t_turn, _, _, after = jumps[id(c)]
            if t_turn < t:
                after.append(k)
        for t_turn, x_after, p_after, after in jumps.values():
            if after:
                xs[after], ps[after] = self._carry_over(x_after, p_after, ts[after] - t_turn)
        return xs, ps

    def _carry_over(self, x: np.ndarray, p: np.ndarray, s: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """`_carry` over each interval of s (K,): (K, 6), (K, 6, 6), the same numbers."""
        if len(s) == 1:  # one tick (states_at): the plain step, a batch of one costs more
            x1, p1 = self._carry(x, p, float(s[0]))
            return x1[None], p1[None]
        return carry_many(x, p, s, self.cfg.accel_noise_density)

    def _in_contact(self, t: float, exposures: tuple[float, float] | None,
                    finder: ContactFinder | None) -> bool:
        """Was frame t exposed across or within the contact the joint states predict next?

        A frame whose two exposures straddle the impact, or one exposed while the ball is on
        the face (the turn comes 0..contact_duration after the touch; a real ball is in contact
        for about that long, deformed), is neither a point of the flight before nor of the one
        after: taken as one (the re-fit's split model assumes an instantaneous jump), its
        state for the next frame period was metres per second off (issue 12's drawn cameras:
        vz 7.6 for 3.1 m/s). It tells nearly nothing about the velocity after the impact, so
        it is left out: the published states are carried through the contact by eq. (3)
        (`predict_through`), and the next frame opens the re-fit as after any impact. Only
        for a contact whose surface has a restitution law (else nothing would carry the
        states through), within the touch time's uncertainty (contact_time_sigmas).
        """
        if finder is None or self.n_updates < 3:
            return False
        first, last = (t, t) if exposures is None else (min(exposures), max(t, *exposures))
        # A touch predicted up to contact_duration after the frame may be its own (the
        # prediction's margin); the joint states may end at the frame's stamp: extrapolate.
        reach = self.cfg.contact_duration
        c = finder.first_contact(self.x, self.t, self.t, last + reach, last - first + 2 * reach)
        if self._restitution(c) is None:
            return False
        p_pos = self.predict(c.time)[1][:3, :3]
        margin = self.cfg.contact_time_sigmas * math.sqrt(
            float(c.normal @ p_pos @ c.normal)) / c.closing_speed
        return first <= c.time + self.cfg.contact_duration + margin and last >= c.time - margin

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

    def _eq3(
        self, x: np.ndarray, p: np.ndarray, c: Contact, e: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (3) at contact c with restitution e on candidates (K, 6) / (K, 6, 6); the law's
        own spread on v_n+ is restitution_sigma x the closing speed."""
        return flight_batch.restitution_jump(x, p, c.normal, e, c.surface_speed,
                                             (self.cfg.restitution_sigma * c.closing_speed) ** 2)
