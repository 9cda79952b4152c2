"""rclpy glue shared by the recorder and the player: QoS conversion, message classes, waiting.

Converts between rclpy's :class:`~rclpy.qos.QoSProfile` and the bag's
:class:`~juggler_bringup.bag_metadata.QosProfile`, and picks the QoS to subscribe or publish
with from a list of offered profiles the way rosbag2 adapts it.
"""

from __future__ import annotations

import importlib
import time
from typing import Any, Callable, Iterable

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from .bag_metadata import INFINITE_DURATION
from .bag_metadata import QosProfile as BagQos
from .msg_definitions import split_type_name

__all__ = [
    'RECORD_DEPTH',
    'bag_qos_from_rclpy',
    'message_class',
    'publisher_qos',
    'subscription_qos',
    'wait_until',
]

RECORD_DEPTH = 1000
"""History depth of the recorder's subscriptions (a deep reader cache: nothing dropped)."""

_INFINITE_NS = INFINITE_DURATION['sec'] * 10**9 + INFINITE_DURATION['nsec']
# Fast DDS reports an infinite duration as 0x7FFFFFFF s + 0xFFFFFFFF ns.
_DDS_INFINITE_SEC = 0x7FFFFFFF


def message_class(type_name: str) -> Any:
    """Import the Python class of ``pkg/msg/Type``."""
    package, namespace, name = split_type_name(type_name)
    try:
        return getattr(importlib.import_module(f'{package}.{namespace}'), name)
    except (ImportError, AttributeError):
        raise LookupError(f'cannot import message class {type_name}: is {package} built and '
                          'installed in this Python environment?') from None


def _policy_name(policy: Any) -> str:
    return policy.name.lower()


def _duration_dict(duration: Duration) -> dict[str, int]:
    ns = duration.nanoseconds
    if ns <= 0 or ns >= _INFINITE_NS or ns // 10**9 >= _DDS_INFINITE_SEC:
        return dict(INFINITE_DURATION) if ns != 0 else {'sec': 0, 'nsec': 0}
    return {'sec': ns // 10**9, 'nsec': ns % 10**9}


def bag_qos_from_rclpy(qos: QoSProfile) -> BagQos:
    """The bag form of an rclpy QoS profile (as seen in a publisher's endpoint info)."""
    return BagQos(
        history=_policy_name(qos.history), depth=int(qos.depth),
        reliability=_policy_name(qos.reliability), durability=_policy_name(qos.durability),
        deadline=_duration_dict(qos.deadline), lifespan=_duration_dict(qos.lifespan),
        liveliness=_policy_name(qos.liveliness),
        liveliness_lease_duration=_duration_dict(qos.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions))


def _all(profiles: list[BagQos], attr: str, value: str) -> bool:
    return bool(profiles) and all(getattr(p, attr) == value for p in profiles)


def subscription_qos(offered: Iterable[BagQos], depth: int = RECORD_DEPTH) -> QoSProfile:
    """QoS to record with: reliable when every publisher is, transient local likewise."""
    profiles = list(offered)
    reliable = not profiles or _all(profiles, 'reliability', 'reliable')
    latched = _all(profiles, 'durability', 'transient_local')
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def publisher_qos(offered: Iterable[BagQos], depth: int = RECORD_DEPTH) -> QoSProfile:
    """QoS to replay with: the recorded offer (reliable/latched only if all offers were)."""
    profiles = list(offered)
    qos = subscription_qos(profiles, depth)
    if profiles:
        qos.depth = max(max(p.depth for p in profiles), qos.depth)
        qos.liveliness = LivelinessPolicy.AUTOMATIC
    return qos


def wait_until(condition: Callable[[], bool], timeout: float, poll: float = 0.05) -> bool:
    """Poll ``condition`` until it holds or ``timeout`` seconds pass; returns whether it held."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() >= deadline:
            return False
        time.sleep(poll)
    return True
