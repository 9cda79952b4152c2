"""A burst's first ticks sent ahead of the rest (real time).

A law computes a frame's burst tick by tick (a reference a control tick, ~12 of them in real
time), but the torque loop needs only the first ones soon: its next control tick comes within one
period, the later ticks' references are needed later. Sent as one message, the next tick's
reference waits for the whole burst's computation; sent as two, the first ``first`` points leave
as soon as they are computed and the rest follow in one more message (two messages a frame, still
six times fewer than one a tick). A controller takes any number of trajectories (a tick's newest
point counts), so the split changes when the points arrive, not what they are.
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


def first_points_parameter(node, lockstep: bool, default: int = 2) -> int:
    """The ``realtime_first_points`` parameter of a law node (0 in lockstep, where nothing waits
    for the clock and one message a burst is the cheaper)."""
    from juggler_interfaces.parameters import describe
    value = node.declare_parameter('realtime_first_points', default, describe(
        'real time: the first this many reference points of a burst go out in a message of '
        'their own as soon as they are computed, the rest in a second one (0: one message a '
        'burst)')).value
    if value < 0:
        raise ValueError(f'realtime_first_points must be >= 0, got {value!r}')
    return 0 if lockstep else int(value)
