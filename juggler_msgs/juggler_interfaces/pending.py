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


def newest_burst(stamps: list[int]) -> int:
    """Where the newest burst starts in messages taken in arrival order (their stamps).

    A burst (the observer's states of one frame, the ticks it covers in increasing order)
    supersedes an earlier burst's states of the same ticks, and the ticks before its first one
    are past when it is published: in a backlog only the last strictly increasing run counts.
    """
    start = len(stamps) - 1
    while start > 0 and stamps[start - 1] < stamps[start]:
        start -= 1
    return max(start, 0)


def _counter_name(subscription: Subscription) -> str:
    """The topic's last name, for the ``in/<topic>`` counters (``/ball/states`` -> ``states``)."""
    return subscription.topic_name.rsplit('/', 1)[-1]


def take_newest_burst(subscription: Subscription, first: Any, diag: Any) -> list[Any]:
    """Real time: ``first`` (the message the executor took, as its view if the subscription is
    raw) and what else ``subscription`` holds, cut to the newest burst (:func:`newest_burst`);
    counts ``in/<topic>`` and ``stale_<topic>_skipped`` on ``diag`` (a NodeDiagnostics)."""
    name = _counter_name(subscription)
    batch = [first, *take_pending(subscription)]
    if subscription.raw:      # CDR bytes: read as their views (juggler_interfaces.cdr_views)
        view = VIEWS[subscription.msg_type]
        batch = [first] + [v for v in (view_or_reject(view, data, diag, f'bad_{name}')
                                       for data in batch[1:]) if v is not None]
    start = newest_burst([to_ns(m.header.stamp) for m in batch])
    diag.count(f'in/{name}', len(batch))
    if start:
        diag.count(f'stale_{name}_skipped', start)
    return batch[start:]


def states_to_compute(subscription: Subscription, first: Any, diag: Any,
                      lockstep: bool, now_ns: int = 0, lead_ns: int = 0) -> list[Any]:
    """The messages a law computes for, ``first`` being the one the executor took: in lockstep
    ``first`` alone (every tick's state counts, in order; counted as ``in/<topic>``), in real time
    the newest burst of what is queued (:func:`take_newest_burst`) without the states whose
    output, for ``stamp + lead_ns``, is already past at ``now_ns`` (the torque loop has commanded
    that tick: computing it would only be refused downstream as late; counted
    ``past_<topic>_skipped``)."""
    if lockstep:
        diag.count(f'in/{_counter_name(subscription)}')
        return [first]
    burst = take_newest_burst(subscription, first, diag)
    current = [m for m in burst if to_ns(m.header.stamp) + lead_ns >= now_ns]
    if len(current) < len(burst):
        diag.count(f'past_{_counter_name(subscription)}_skipped', len(burst) - len(current))
    return current
