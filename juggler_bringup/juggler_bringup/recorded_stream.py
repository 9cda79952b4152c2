"""What of a topic's raw (CDR) messages goes into the bag: repeats and messages past the end out.

Core module (no rclpy). Two rules make a lockstep run's bag a function of its seed alone:

* **A repeat is not recorded twice.** The lockstep simulator sends the newest message of each of
  its topics again when a tick stalls (``juggler_sim`` ``resend_after``: a message lost to late
  discovery would otherwise stall the chain for ever). Every node takes a stamp once, and so
  must the bag: a stamped message byte-identical to the one recorded last on its topic is the
  same sample sent again, counted, not written (seen: ``/sim/ball_truth`` stamped 2 ms twice in
  the bag of a run beside a CPU hog, none in the quiet run). Only *stamped* types are compared
  (first field a ``std_msgs/Header`` or a ``builtin_interfaces/Time``): by the topic contract
  a stamp is published once, whereas an unstamped message (a constant ``std_msgs/Bool``) may
  legitimately repeat.
* **Nothing stamped after the run's end.** ``juggler run --duration D`` ends the lockstep
  simulator at the tick ``t = D`` (``end_time``); the nodes downstream still publish for stamps
  a little past it (the observer releases ticks up to a frame's stamp + ``vision_delay``), and
  how many of those arrive before the recorder stops depends on the load. With ``end_ns`` set,
  a stamped message stamped later is counted, not written, so every run ends at the same tick.
"""

from __future__ import annotations

import struct
from collections import Counter
from typing import Iterable

__all__ = ['STAMP_FIELD_TYPES', 'StreamFilter', 'is_stamped', 'raw_stamp_ns']

STAMP_FIELD_TYPES = ('std_msgs/Header', 'builtin_interfaces/Time')
"""A message whose first field has one of these types starts (after the 4-byte CDR
encapsulation) with ``int32 sec, uint32 nanosec``: its stamp, readable without deserializing."""

_CDR_HEADER = 4
_STAMP = struct.Struct('<iI')
_STAMP_BE = struct.Struct('>iI')


def is_stamped(field_types: Iterable[str]) -> bool:
    """Whether a message type whose fields have ``field_types`` (in order) begins with a stamp."""
    first = next(iter(field_types), None)
    return first in STAMP_FIELD_TYPES


def raw_stamp_ns(data: bytes) -> int:
    """The stamp of a serialized stamped message, ns (CDR little or big endian)."""
    if len(data) < _CDR_HEADER + _STAMP.size:
        raise ValueError(f'a stamped message needs at least {_CDR_HEADER + _STAMP.size} bytes, '
                         f'got {len(data)}')
    little = data[1] & 1  # encapsulation id 0x0001 (CDR_LE) / 0x0000 (CDR_BE)
    sec, nsec = (_STAMP if little else _STAMP_BE).unpack_from(data, _CDR_HEADER)
    return sec * 1_000_000_000 + nsec


class StreamFilter:
    """Decides, per topic, which raw messages are recorded; counts what it leaves out.

    ``dropped[(topic, reason)]`` with reason ``'repeat'`` or ``'after_end'``.
    """

    def __init__(self, end_ns: int | None = None) -> None:
        self.end_ns = end_ns
        self._stamped: dict[str, bool] = {}
        self._last: dict[str, bytes] = {}
        self.dropped: Counter[tuple[str, str]] = Counter()

    def add_topic(self, topic: str, stamped: bool) -> None:
        self._stamped[topic] = stamped

    def keep(self, topic: str, data: bytes) -> bool:
        """Whether ``data`` (one message of ``topic``) goes into the bag."""
        if not self._stamped.get(topic, False):
            return True
        if self.end_ns is not None and raw_stamp_ns(data) > self.end_ns:
            self.dropped[(topic, 'after_end')] += 1
            return False
        if self._last.get(topic) == data:
            self.dropped[(topic, 'repeat')] += 1
            return False
        self._last[topic] = bytes(data)
        return True

    def summary(self) -> str:
        return ', '.join(f'{topic} {reason} {n}' for (topic, reason), n in
                         sorted(self.dropped.items())) or 'none'
