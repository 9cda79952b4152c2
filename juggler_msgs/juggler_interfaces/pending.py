"""Take what a subscription has received and not yet delivered, at once (a bulk read).

Two uses, both without a wake-up per message:

* a reader that no executor spins (a subscription on a helper node), drained when its owner
  needs it: a driver reads the newest command at its cycle, the observer the joint states once a
  frame, the real-time controller its references at each control tick;
* in real time, a subscriber that takes the rest of its queue inside the callback of the first
  message, so it can act on the newest data only (latest-data-wins) instead of working through
  a backlog of stale messages in order (the reliable keep-last queues hold up to 2 s of them).

A message taken here is not delivered to the subscription's callback again (rclpy's executors
take before they call, and find nothing).
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription

from juggler_interfaces.cdr_views import VIEWS, view_or_reject
from juggler_interfaces.stamps import to_ns


def take_pending(subscription: Subscription) -> list[Any]:
    """Every message ``subscription`` holds, oldest first (empty when there is none); a raw
    subscription's as their CDR bytes (juggler_interfaces.cdr_views)."""
    out = []
    handle = subscription.handle
    with handle:
        while (taken := handle.take_message(subscription.msg_type,
                                            subscription.raw)) is not None:
            out.append(taken[0])
    return out


def unspun_reader(owner: Node, suffix: str, msg_type: type, topic: str,
                  qos: QoSProfile, raw: bool = False) -> tuple[Node, Subscription]:
    """A subscription on a helper node named ``<owner>_<suffix>`` that no executor spins.

    It is read with :func:`take_pending` (``raw``: as CDR bytes); the owner destroys the helper
    node with itself. The helper gets its own ``__node`` remap: a command line's ``-r
    __node:=NAME`` would otherwise give both nodes one name (topic remaps still apply to it).
    """
    name = f'{owner.get_name()}_{suffix}'
    helper = Node(name, namespace=owner.get_namespace(), context=owner.context,
                  cli_args=['--ros-args', '-r', f'__node:={name}'])
    return helper, helper.create_subscription(msg_type, topic, lambda _msg: None, qos, raw=raw)


def _counter_name(subscription: Subscription) -> str:
    """The topic's last name, for the ``in/<topic>`` counters (``/ball/states`` -> ``states``)."""
    return subscription.topic_name.rsplit('/', 1)[-1]


def _span(message: Any, field: str) -> tuple[int, int] | None:
    """The first and last tick stamps of a trajectory's ``field`` items (None: no items)."""
    items = getattr(message, field)
    if not items:
        return None
    return to_ns(items[0].header.stamp), to_ns(items[-1].header.stamp)


def newest_burst_parts(spans: list[tuple[int, int] | None]) -> list[int]:
    """Of messages in arrival order, given as the (first, last) tick stamps of each (None: no
    ticks), the indices of the newest burst's parts, oldest first: the newest message with
    ticks, and before it each message that ends before the part after it begins (stopping at
    the first that does not: an older burst, overlapping the next one's ticks)."""
    newest = max((i for i, span in enumerate(spans) if span is not None), default=None)
    if newest is None:
        return []
    taken = [newest]
    begins = spans[newest][0]
    for i in range(newest - 1, -1, -1):
        span = spans[i]
        if span is None:
            continue
        if span[1] >= begins:
            break
        taken.append(i)
        begins = span[0]
    return taken[::-1]


def take_newest_burst(subscription: Subscription, first: Any, diag: Any,
                      field: str = 'states') -> list[Any]:
    """Real time: the newest burst among ``first`` (the message the executor took, as its view
    if the subscription is raw) and what else ``subscription`` holds (latest-data-wins: a newer
    frame's burst supersedes an older one's ticks, and the ticks before its first one are past).

    A burst may come in parts (the observer sends its first ticks ahead of the rest): the
    newest message is the newest burst's last part, and each queued message before it that ends
    before the part after it begins is an earlier part (the ticks of one burst are disjoint and
    in order; an older frame's burst overlaps the next frame's, as its horizon reaches past the
    next frame's arrival). Returns those messages' ``field`` items, oldest first. Counts
    ``in/<topic>`` and ``stale_<topic>_skipped`` (the messages left out) on ``diag`` (a
    NodeDiagnostics); queued bytes that do not decode are counted ``bad_<topic>``."""
    name = _counter_name(subscription)
    rest = take_pending(subscription)
    diag.count(f'in/{name}', 1 + len(rest))
    view = VIEWS[subscription.msg_type] if subscription.raw else None
    messages = [first] + [m for m in (data if view is None else
                                      view_or_reject(view, data, diag, f'bad_{name}')
                                      for data in rest) if m is not None]
    taken = newest_burst_parts([_span(m, field) for m in messages])
    skipped = len(messages) - len(taken)
    if skipped:
        diag.count(f'stale_{name}_skipped', skipped)
    return [item for i in taken for item in getattr(messages[i], field)]


def ticks_to_compute(subscription: Subscription, first: Any, diag: Any, lockstep: bool,
                     now_ns: int = 0, lead_ns: int = 0, field: str = 'states') -> list[Any]:
    """The per-tick items (``first.<field>``: a BallStateTrajectory's states) a law computes
    for, ``first`` being the trajectory the executor took: in lockstep all of ``first``'s (every
    tick's state counts, in order; counted ``in/<topic>``), in real time those of the newest
    burst queued (:func:`take_newest_burst`) without the ticks whose output, for ``stamp +
    lead_ns``, is already past at ``now_ns`` (the torque loop has commanded that tick:
    computing it would only be refused downstream as late; counted ``past_<topic>_skipped``)."""
    if lockstep:
        diag.count(f'in/{_counter_name(subscription)}')
        return list(getattr(first, field))
    items = take_newest_burst(subscription, first, diag, field)
    current = [m for m in items if to_ns(m.header.stamp) + lead_ns >= now_ns]
    if len(current) < len(items):
        diag.count(f'past_{_counter_name(subscription)}_skipped', len(items) - len(current))
    return current
