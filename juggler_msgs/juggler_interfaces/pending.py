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


def take_newest(subscription: Subscription, first: Any, diag: Any) -> Any:
    """Real time: the newest of ``first`` (the message the executor took, as its view if the
    subscription is raw) and what else ``subscription`` holds (latest-data-wins: a newer frame's
    trajectory supersedes an older one's ticks, and the ticks before its first one are past).
    Counts ``in/<topic>`` and ``stale_<topic>_skipped`` (the older messages) on ``diag`` (a
    NodeDiagnostics); queued bytes that do not decode are counted ``bad_<topic>``."""
    name = _counter_name(subscription)
    rest = take_pending(subscription)
    diag.count(f'in/{name}', 1 + len(rest))
    newest = first
    view = VIEWS[subscription.msg_type] if subscription.raw else None
    while rest:
        data = rest.pop()
        taken = data if view is None else view_or_reject(view, data, diag, f'bad_{name}')
        if taken is not None:
            newest = taken
            break
    skipped = len(rest) + (newest is not first)
    if skipped:
        diag.count(f'stale_{name}_skipped', skipped)
    return newest


def ticks_to_compute(subscription: Subscription, first: Any, diag: Any, lockstep: bool,
                     now_ns: int = 0, lead_ns: int = 0, field: str = 'states') -> list[Any]:
    """The per-tick items (``first.<field>``: a BallStateTrajectory's states) a law computes
    for, ``first`` being the trajectory the executor took: in lockstep all of ``first``'s (every
    tick's state counts, in order; counted ``in/<topic>``), in real time those of the newest
    trajectory queued (:func:`take_newest`) without the ticks whose output, for ``stamp +
    lead_ns``, is already past at ``now_ns`` (the torque loop has commanded that tick:
    computing it would only be refused downstream as late; counted ``past_<topic>_skipped``)."""
    if lockstep:
        diag.count(f'in/{_counter_name(subscription)}')
        return list(getattr(first, field))
    items = getattr(take_newest(subscription, first, diag), field)
    current = [m for m in items if to_ns(m.header.stamp) + lead_ns >= now_ns]
    if len(current) < len(items):
        diag.count(f'past_{_counter_name(subscription)}_skipped', len(items) - len(current))
    return current
