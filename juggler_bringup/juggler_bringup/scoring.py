"""What a juggling run scores: strikes, wall hits, drops, runs, hit points and apexes. No ROS.

The one definition of each score, from a ball's contacts in time order (the simulator's
``/sim/impacts``, ``juggler_msgs/ImpactEvent``: ``body`` is the category of what the ball
touched, see ``juggler_sim.scene``'s ``surface_categories``). ``juggler analyze``
(bag_analysis), the video's counters (bag_video), the experiments' probe and the tests all
call these functions.

- **strike**: a contact with a striker, the paddle or the racket.
- **drop**: a floor contact whose previous contact was not the floor: a ball bouncing or
  rolling on the floor is one drop, and a ball struck again after it (a respawn) can drop again.
- **run**: strikes (or wall hits) with no floor or arm contact between them; a floor or arm
  contact ends the run (the arm's links are not a striking surface; the ball is lost).
- **wall hit**: a strike whose flight since the previous strike met the wall (the wall
  juggler's cycle racket -> wall -> racket, Nakashima et al. sec. 5).
- **hit point**: the ball centre at first contact with the striker, contact point + r n (the
  contact point alone lies r below it on a level paddle, and the racket is tilted); its error
  is the (x, y) hit point minus the target (x_bd, y_bd), summarised by mean, RMS and max |e|.
- **apex**: the highest point of one flight (the time between two contacts), found at the
  highest truth sample and refined ballistically; a flight still rising or already falling at
  either end has none. A *struck apex* is one of a flight a strike started.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from juggler_interfaces.ballistics import apex_time, predict_ball

__all__ = [
    'ARM', 'BALL', 'BALL_RADIUS', 'FLOOR', 'PADDLE', 'RACKET', 'RUN_ENDERS', 'STRIKERS', 'WALL',
    'Apex', 'Impact', 'Tally', 'apex_between', 'contact_centre', 'count_drops', 'flight_apexes',
    'hit_point', 'hit_point_errors', 'is_drop', 'is_strike', 'longest_run', 'longest_wall_run',
    'struck_apexes', 'tally', 'wall_hit_flags', 'wall_runs',
]

#: ImpactEvent.body values (juggler_sim.scene surface categories; every other geom is 'arm')
PADDLE, RACKET, WALL, FLOOR, ARM, BALL = 'paddle', 'racket', 'wall', 'floor', 'arm', 'ball'
STRIKERS = frozenset({PADDLE, RACKET})
#: contacts that end a run of strikes or wall hits
RUN_ENDERS = frozenset({FLOOR, ARM})
#: the simulated ping-pong ball's radius (m), juggler_sim.scene.BALL_RADIUS
BALL_RADIUS = 0.02


@dataclass(frozen=True)
class Impact:
    """One contact of a ball (an ImpactEvent)."""

    t: float
    ball_id: int
    body: str
    position: tuple[float, float, float]
    velocity_before: tuple[float, float, float]
    velocity_after: tuple[float, float, float]
    #: unit contact normal from the body toward the ball
    normal: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: velocity of the struck body's contact point (m/s)
    body_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Apex:
    """Highest point of one flight; ``after_body`` is what started the flight (None: spawn)."""

    t: float
    position: tuple[float, float, float]
    after_body: str | None


def is_strike(body: str) -> bool:
    return body in STRIKERS


def is_drop(previous_body: str | None, body: str) -> bool:
    """Whether contact ``body`` after ``previous_body`` (None: the first contact) is a drop."""
    return body == FLOOR and previous_body != FLOOR


def count_drops(bodies: Iterable[str]) -> int:
    """Drops in a ball's contact sequence (see the module's definition)."""
    drops, previous = 0, None
    for body in bodies:
        drops += is_drop(previous, body)
        previous = body
    return drops


def longest_run(bodies: Iterable[str]) -> int:
    """Most strikes in a row without a floor or arm contact between them."""
    best = run = 0
    for body in bodies:
        if body in STRIKERS:
            run += 1
            best = max(best, run)
        elif body in RUN_ENDERS:
            run = 0
    return best


def wall_hit_flags(bodies: Sequence[str]) -> list[tuple[int, bool]]:
    """(index into ``bodies``, is a wall hit) for every strike."""
    out, met_wall = [], False
    for k, body in enumerate(bodies):
        if body == WALL:
            met_wall = True
        elif body in STRIKERS:
            out.append((k, met_wall))
            met_wall = False
        elif body in RUN_ENDERS:
            met_wall = False
    return out


def wall_runs(bodies: Sequence[str]) -> list[tuple[int, int]]:
    """(index into ``bodies``, place in its run 1, 2, ...) of every wall hit.

    A run of wall hits ends at a strike that is not one (no wall since the strike before) or at
    a floor or arm contact.
    """
    out, run, last = [], 0, -1
    for k, wall_hit in wall_hit_flags(bodies):
        if any(b in RUN_ENDERS for b in bodies[last + 1:k]):
            run = 0
        run = run + 1 if wall_hit else 0
        if wall_hit:
            out.append((k, run))
        last = k
    return out


def longest_wall_run(bodies: Sequence[str]) -> int:
    """Most wall hits in a row (see :func:`wall_runs`)."""
    return max((run for _, run in wall_runs(bodies)), default=0)


@dataclass(frozen=True)
class Tally:
    """The counts of one ball's contact sequence."""

    strikes: int
    wall_hits: int
    drops: int
    longest_run: int
    longest_wall_run: int


def tally(bodies: Sequence[str]) -> Tally:
    """Strikes, wall hits, drops and the longest runs of one ball's contacts (time order)."""
    bodies = list(bodies)
    return Tally(sum(is_strike(b) for b in bodies), len(wall_runs(bodies)), count_drops(bodies),
                 longest_run(bodies), longest_wall_run(bodies))


def contact_centre(point: Sequence[float], normal: Sequence[float],
                   radius: float = BALL_RADIUS) -> np.ndarray:
    """Ball centre at a contact: the contact point + ``radius`` along the unit contact normal
    (from the body toward the ball)."""
    return np.asarray(point, dtype=float) + radius * np.asarray(normal, dtype=float)


def hit_point(impact: Impact, radius: float = BALL_RADIUS) -> tuple[float, float, float]:
    """Ball centre at first contact (:func:`contact_centre` of the impact)."""
    return tuple(float(c) for c in contact_centre(impact.position, impact.normal, radius))


def hit_point_errors(points: Sequence[Sequence[float]] | np.ndarray, target: Sequence[float]
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean, RMS and max |e| of e = (x, y) hit points minus ``target`` (x_bd, y_bd), m.

    ``points`` is (n, 2) (or (n, 3): z is left out); NaN (2,) each without points.
    """
    p = np.asarray(points, dtype=float)
    e = p.reshape(-1, p.shape[-1] if p.size else 2)[:, :2] - np.asarray(target, dtype=float)
    if len(e) == 0:
        return np.full(2, np.nan), np.full(2, np.nan), np.full(2, np.nan)
    return e.mean(axis=0), np.sqrt((e ** 2).mean(axis=0)), np.abs(e).max(axis=0)


def apex_between(t: np.ndarray, p: np.ndarray, v: np.ndarray, t0: float, t1: float
                 ) -> tuple[float, tuple[float, float, float]] | None:
    """(time, ball centre) of the apex of the flight in the open interval (t0, t1), or None.

    ``t`` sorted truth stamps, ``p`` and ``v`` (n, 3) positions and velocities. The highest
    sample is refined along the drag-free parabola (exact for ballistic flight; a wall contact
    leaves v_z alone).
    """
    i0, i1 = np.searchsorted(t, t0, side='right'), np.searchsorted(t, t1, side='left')
    if i1 - i0 < 3:
        return None
    k = i0 + int(np.argmax(p[i0:i1, 2]))
    if k in (i0, i1 - 1):
        return None  # still rising or already falling at the ends: no apex in this flight
    dt = apex_time(v[k, 2])
    position = predict_ball(np.concatenate([p[k], v[k]]), dt)[:3]
    return float(t[k] + dt), tuple(float(x) for x in position)


def flight_apexes(t: np.ndarray, p: np.ndarray, v: np.ndarray, impacts: Sequence[Impact]
                  ) -> list[Apex]:
    """The apex of every flight between consecutive contacts (and before the first one)."""
    bounds = [(-math.inf, None)] + [(i.t, i.body) for i in impacts] + [(math.inf, None)]
    apexes = []
    for (t0, body), (t1, _) in zip(bounds[:-1], bounds[1:]):
        found = apex_between(t, p, v, t0, t1)
        if found is not None:
            apexes.append(Apex(found[0], found[1], body))
    return apexes


def struck_apexes(apexes: Sequence[Apex]) -> list[Apex]:
    """The apexes of flights started by a strike (not by a release, the floor or the wall)."""
    return [a for a in apexes if a.after_body in STRIKERS]
