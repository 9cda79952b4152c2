"""Closed loop of the wall law with an ideal racket: pure numpy, for tests, sweeps and plots.

The ball flies without drag (eqs. 5-6), rebounds from the smooth wall at x = l - r (eq. 7 without
V_R) and from the racket by the full 3-D eq. (7). The racket follows eq. (11) perfectly on the
*measured* ball, so it meets the ball on the hitting plane z = p_h with velocity (0, v_by, -k_h
v_bz) (measured), its face set by the law's command. The law decides from one measurement per
flight, taken ``decision_lead`` seconds before the hit (after the wall rebound or before it, eq.
28's two cases); measurement noise is white Gaussian on position and velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from juggler_control.impact_model import predict_ball
from juggler_control.wall_law import (
    HitCommand,
    HitPrediction,
    Unreachable,
    WallLaw,
    WallLawParams,
    closed_loop_multiplier,
    equilibrium_product,
    racket_normal,
    racket_rebound,
    wall_hit_command,
    wall_rebound,
    x_bd_range,
)
from juggler_interfaces.ballistics import apex_height, fall_time

Array = np.ndarray

#: Side of the racket face (m): the ball must land within half of it from the racket centre.
RACKET_SIDE = 0.150


@dataclass(frozen=True)
class WallSimConfig:
    """Measurement noise (1 sigma), when the law looks, and how far the racket may move."""

    noise_position: float = 0.0     # m
    noise_velocity: float = 0.0     # m/s
    decision_lead: float = 0.2      # s before the hit
    workspace: float = 0.15         # the racket's room around (x_bd, y_bd), m
    seed: int = 0


@dataclass(frozen=True)
class Hit:
    """One racket hit: time, ball before / after, the command, whether the flight before met the
    wall."""

    time: float
    position: Array
    v_in: Array
    v_out: Array
    command: HitCommand
    after_wall: bool
    wall_phase: bool


@dataclass
class WallRun:
    """A simulation: the hits in order, and why it stopped early (None if it did not)."""

    hits: list[Hit] = field(default_factory=list)
    failure: str | None = None

    def hit_points(self, wall_only: bool = True) -> Array:
        """(n, 3) ball positions at the hits that ended a wall flight (or all hits)."""
        rows = [h.position for h in self.hits if h.after_wall or not wall_only]
        return np.array(rows).reshape(-1, 3)

    def consecutive_wall_hits(self) -> int:
        """Length of the final run of hits each preceded by a wall rebound."""
        n = 0
        for h in reversed(self.hits):
            if not h.after_wall:
                break
            n += 1
        return n

    def apexes(self) -> Array:
        """Apex height of each flight after a hit."""
        return np.array([apex_height(h.position[2], h.v_out[2]) for h in self.hits])


def _fly(w: Array, p: WallLawParams) -> tuple[float, float | None]:
    """Time until the ball state w (just after a hit or anywhere in flight) falls to p_h, and the
    time of the wall rebound on the way (None if it falls first)."""
    t_fall = fall_time(w[2], w[5], p.p_h, p.gravity)
    if t_fall is None:
        raise Unreachable('below the hitting plane')
    if w[3] > 0.0 and (p.wall_x - w[0]) < w[3] * t_fall:
        return t_fall, (p.wall_x - w[0]) / w[3]
    return t_fall, None


def _state_at(w: Array, s: float, t_wall: float | None, p: WallLawParams) -> Array:
    """Ball state s seconds after w, through the wall rebound at t_wall."""
    if t_wall is None or s <= t_wall:
        return predict_ball(w, s, p.gravity)
    ww = predict_ball(w, t_wall, p.gravity)
    ww[3:] = wall_rebound(ww[3:], p.e_w)
    return predict_ball(ww, s - t_wall, p.gravity)


def simulate(params: WallLawParams, w0: Array, hits: int, config: WallSimConfig | None = None,
             wall_phase: bool = False) -> WallRun:
    """Fly the ball from state w0 = (p, v) through ``hits`` racket hits (fewer if it fails)."""
    cfg = WallSimConfig() if config is None else config
    rng = np.random.default_rng(cfg.seed)
    law = WallLaw(params, wall_phase=wall_phase)
    run = WallRun()
    w, t = np.asarray(w0, dtype=float), 0.0
    noise = np.concatenate([np.full(3, cfg.noise_position), np.full(3, cfg.noise_velocity)])
    for _ in range(hits):
        t_fall, t_wall = _fly(w, params)
        if law.wall_phase and t_wall is None and run.hits:
            run.failure = 'the ball fell before it reached the wall'
            return run
        measured = (
            _state_at(w, max(0.0, t_fall - cfg.decision_lead), t_wall, params)
            + rng.normal(size=6) * noise
        )
        try:
            cmd = law.command(measured[:3], measured[3:])
        except Unreachable as err:
            run.failure = f'law: {err}'
            return run
        before = _state_at(w, t_fall, t_wall, params)
        if abs(before[0] - cmd.x_hat) > RACKET_SIDE / 2:
            run.failure = f'ball missed the racket: x {before[0]:.3f} vs racket {cmd.x_hat:.3f}'
            return run
        if max(abs(cmd.x_hat - params.x_bd), abs(before[1] - params.y_bd)) > cfg.workspace:
            run.failure = f'hit point {before[:2]} out of the racket workspace'
            return run
        v_meas = before[3:] + rng.normal(size=3) * cfg.noise_velocity
        v_racket = np.array([0.0, v_meas[1], -cmd.k_h * v_meas[2]])
        v_out = racket_rebound(before[3:], v_racket, racket_normal(cmd), params.e)
        t += t_fall
        run.hits.append(
            Hit(
                t,
                before[:3].copy(),
                before[3:].copy(),
                v_out,
                cmd,
                t_wall is not None,
                law.wall_phase,
            )
        )
        if v_out[2] <= 0.0:
            run.failure = 'the ball left the racket downward'
            return run
        w = np.concatenate([before[:3], v_out])
    return run


def steady_incoming_velocity(p: WallLawParams) -> Array:
    """Ball velocity just before a hit on the periodic orbit through x_bd with the target apex."""
    apex = p.wall_start_apex + 0.05 if p.apex_height is None else p.apex_height
    vz = math.sqrt(2.0 * p.gravity * (apex - p.p_h))
    return np.array([-p.e_w * equilibrium_product(p) / vz, 0.0, -vz])


def hit_point_map(x_b: float, v_in: Array, p: WallLawParams) -> tuple[float, Array]:
    """One exact cycle from a hit at (x_b, y_bd, p_h) with incoming v_in, perfectly known:
    the law's command, eq. (7) at the racket, the flight, the wall, the fall to p_h.
    Returns x_b[i+1] and the next incoming velocity."""
    pred = HitPrediction(0.0, np.array([x_b, p.y_bd, p.p_h]), np.asarray(v_in, float), False)
    cmd = wall_hit_command(pred, p)
    v_out = racket_rebound(
        pred.velocity, np.array([0.0, v_in[1], -cmd.k_h * v_in[2]]), racket_normal(cmd), p.e
    )
    w = np.concatenate([pred.position, v_out])
    t_fall, t_wall = _fly(w, p)
    if t_wall is None:
        raise Unreachable('the ball falls before the wall')
    after = _state_at(w, t_fall, t_wall, p)
    return float(after[0]), after[3:]


def start_state(p: WallLawParams, x0: float, y0: float | None = None, back: float = 0.25) -> Array:
    """A ball state in the wall phase that reaches the hitting plane at (x0, y0) with the steady
    incoming velocity ``back`` seconds later (after its wall rebound)."""
    v = steady_incoming_velocity(p)
    back = min(back, 0.9 * (p.wall_x - x0) / abs(v[0]))
    hit = np.array([x0, p.y_bd if y0 is None else y0, p.p_h, *v])
    return predict_ball(hit, -back, p.gravity)


@dataclass(frozen=True)
class SweepResult:
    """Per target x_bd: eq. (24)'s verdict and what the simulation did. ``errors`` is hits x values
    of x_b[i] - x_bd (NaN after a failure)."""

    x_bd: Array
    multiplier: Array
    in_range: Array
    errors: Array
    completed: Array
    converged: Array


def sweep_x_bd(
    values: Array,
    params: WallLawParams | None = None,
    hits: int = 40,
    offset: float = 0.02,
    config: WallSimConfig | None = None,
) -> SweepResult:
    """Closed-loop convergence across (and beyond) the eq. (24) range: start each run ``offset`` off
    its x_bd in the wall phase and record the hit-point errors."""
    base = WallLawParams() if params is None else params
    errors = np.full((hits, len(values)), np.nan)
    mult, inr, done, conv = [], [], [], []
    for k, x_bd in enumerate(values):
        p = replace(base, x_bd=float(x_bd))
        lo, hi = x_bd_range(p)
        run = simulate(p, start_state(p, x_bd + offset), hits, config, wall_phase=True)
        e = np.array([h.position[0] - x_bd for h in run.hits])
        errors[: len(e), k] = e
        mult.append(closed_loop_multiplier(p))
        inr.append(lo < x_bd < hi)
        done.append(len(run.hits))
        conv.append(run.failure is None and abs(e[-1]) < 0.1 * abs(offset))
    return SweepResult(
        np.asarray(values, float),
        np.array(mult),
        np.array(inr),
        errors,
        np.array(done),
        np.array(conv),
    )


__all__ = [
    'RACKET_SIDE',
    'Hit',
    'SweepResult',
    'WallRun',
    'WallSimConfig',
    'apex_height',
    'hit_point_map',
    'simulate',
    'start_state',
    'steady_incoming_velocity',
    'sweep_x_bd',
]
