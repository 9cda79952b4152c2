"""A burst's first ticks sent ahead of the rest.

A node computes a frame's burst tick by tick (a state or a reference a control tick, ~8 of them
in lockstep, ~12 in real time), but the torque loop needs only the first ones soon: its next
control tick comes within one period (in lockstep the simulator waits for it), the later ticks'
are needed later. Sent as one message, the next tick's point waits for the whole burst's
computation; sent as two, the first ``first`` points leave as soon as they are computed and the
rest follow in one more message (two messages a frame, still four to six times fewer than one a
tick). Readers take any number of trajectories (a tick's newest point counts; in real time the
parts of the newest burst are taken together: juggler_interfaces.pending.take_newest_burst), so
the split changes when the points arrive, not what they are. The ball observer splits its
bursts (``first_states``); a law answers each part with one message, or splits a burst it gets
whole (``first_points``).
"""

from __future__ import annotations

from typing import Callable, Iterable, TypeVar

T = TypeVar('T')


def send_first_ahead(points: Iterable[T | None], send: Callable[[list[T]], None],
                     first: int) -> list[T]:
    """Send ``points`` (computed lazily, in tick order; None: a tick without a point) through
    ``send``: the first ``first`` (> 0) in a message of their own as soon as they are
    computed, the rest in a second one; ``first`` 0: all in one message. No message is sent
    without a point. Returns every point sent, in order."""
    if first < 0:
        raise ValueError(f'first must be >= 0 points, got {first}')
    sent: list[T] = []
    batch: list[T] = []
    for point in points:
        if point is None:
            continue
        batch.append(point)
        if first and not sent and len(batch) == first:
            send(batch)
            sent, batch = batch, []
    if batch:
        send(batch)
    return sent + batch


def first_parameter(node, name: str, what: str, default: int) -> int:
    """A node's ``name`` parameter: the first this many ``what`` of a burst go out in a message of
    their own (0: one message a burst); refused below 0."""
    from juggler_interfaces.parameters import describe
    value = node.declare_parameter(name, default, describe(
        f'the first this many {what} of a burst go out in a message of their own as soon as '
        f'they are computed, the rest in a second one (0: one message a burst)')).value
    if value < 0:
        raise ValueError(f'{name} must be >= 0, got {value!r}')
    return int(value)


def first_points_parameter(node) -> int:
    """A law's ``first_points`` (default 0: the observer already sends a burst's first states
    ahead, and the law answers each part with one message)."""
    return first_parameter(node, 'first_points', 'reference points', 0)
