"""Stamp-by-stamp comparison of what a rerun published with what the bag recorded (core, no rclpy).

A lockstep node is a function of its inputs' stamps and contents, so a rerun of unchanged nodes on
a bag's inputs must publish, stamp for stamp, the same messages the bag recorded. Messages are
keyed by ``header.stamp`` (the time their content is for, docs/architecture.md); the first message
of a stamp counts (a repeat is a resend after ``resend_after``, identical by design). Equal CDR
bytes mean equal messages; otherwise both are decoded and every numeric field compared, so the
report can say by how much and in which field they differ.
"""

from __future__ import annotations

import math
import re
import struct
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping

__all__ = [
    'StampedMessages',
    'TopicComparison',
    'compare_topic',
    'field_differences',
    'field_family',
    'first_per_stamp',
    'format_comparisons',
    'header_stamp_ns',
]

#: stamp (ns) -> CDR bytes of the first message with that stamp
StampedMessages = dict[int, bytes]

_CDR_LITTLE_ENDIAN = (b'\x00\x01', b'\x00\x03')   # plain CDR / parameter-list CDR, little endian
_CDR_BIG_ENDIAN = (b'\x00\x00', b'\x00\x02')


def header_stamp_ns(cdr: bytes | memoryview) -> int:
    """``header.stamp`` in ns of a CDR message whose first field is a ``std_msgs/Header``.

    The stamp (int32 sec, uint32 nanosec) directly follows the 4-byte encapsulation header, so
    it is read without decoding the message (an image is 300 KB).
    """
    data = bytes(cdr[:12])
    if len(data) < 12:
        raise ValueError(f'a stamped CDR message has at least 12 bytes, got {len(data)}')
    if data[:2] in _CDR_LITTLE_ENDIAN:
        sec, nanosec = struct.unpack('<iI', data[4:12])
    elif data[:2] in _CDR_BIG_ENDIAN:
        sec, nanosec = struct.unpack('>iI', data[4:12])
    else:
        raise ValueError(f'unknown CDR encapsulation {data[:2].hex()}; expected 0001 or 0000')
    return sec * 1_000_000_000 + nanosec


def first_per_stamp(messages: Iterable[bytes]) -> StampedMessages:
    """The first message of every stamp, in arrival order."""
    out: StampedMessages = {}
    for data in messages:
        out.setdefault(header_stamp_ns(data), bytes(data))
    return out


def _leaves(value: Any, path: str) -> Iterable[tuple[str, Any]]:
    """(dotted path, leaf value) of a decoded ROS message, arrays element by element."""
    fields = getattr(value, 'get_fields_and_field_types', None)
    if fields is not None:
        for name in fields():
            yield from _leaves(getattr(value, name), f'{path}.{name}' if path else name)
    elif isinstance(value, (str, bytes, bool, int, float)):
        yield path, value
    else:   # sequences, numpy arrays, array.array
        items = list(value)
        yield f'{path}.__len__', len(items)
        for i, item in enumerate(items):
            yield from _leaves(item, f'{path}[{i}]')


def field_differences(recorded: Any, rerun: Any) -> dict[str, float]:
    """Absolute difference of every field that differs, by dotted path (``balls[0].position.z``).

    A field that differs and is not a number (a string, an array of another length) counts as
    an infinite difference: the messages do not describe the same thing.
    """
    a, b = dict(_leaves(recorded, '')), dict(_leaves(rerun, ''))
    out: dict[str, float] = {}
    for path in sorted(set(a) | set(b)):
        x, y = a.get(path), b.get(path)
        if x == y or (isinstance(x, float) and isinstance(y, float)
                      and math.isnan(x) and math.isnan(y)):
            continue
        numeric = isinstance(x, (int, float)) and isinstance(y, (int, float)) \
            and not path.endswith('__len__')
        out[path] = abs(float(x) - float(y)) if numeric else math.inf
    return out


def field_family(path: str) -> str:
    """``balls[0].covariance[35]`` -> ``balls[].covariance[]``: one entry per kind of field."""
    return re.sub(r'\[\d+\]', '[]', path)


@dataclass
class TopicComparison:
    """One output topic, rerun against bag."""

    topic: str
    recorded: int                       # stamps the bag has
    rerun: int                          # stamps the rerun published
    common: int = 0
    differing: int = 0                  # common stamps whose messages differ beyond tolerance
    identical: int = 0                  # common stamps with equal bytes
    max_difference: float = 0.0
    max_difference_field: str = ''
    first_differing_stamp_ns: int | None = None
    #: bag stamps the rerun did not publish, before its last stamp (a hole, not the cut-off end)
    missing: int = 0
    #: bag stamps after the rerun's last stamp (the bag's inputs ended or were cut first)
    missing_at_end: int = 0
    extra: int = 0                      # rerun stamps the bag does not have
    differing_stamps_ns: list[int] = field(default_factory=list, repr=False)
    #: largest difference per kind of field (array indices collapsed), over the common stamps
    field_max: dict[str, float] = field(default_factory=dict)

    def largest_fields(self, count: int = 4) -> list[tuple[str, float]]:
        """The kinds of field that moved most, largest first."""
        return sorted(self.field_max.items(), key=lambda kv: -kv[1])[:count]

    @property
    def ok(self) -> bool:
        return self.common > 0 and self.differing == 0 and self.missing == 0


def compare_topic(topic: str, recorded: StampedMessages, rerun: StampedMessages,
                  decode: Callable[[bytes], Any], tolerance: float = 0.0) -> TopicComparison:
    """Compare ``rerun`` with ``recorded`` stamp by stamp; ``decode`` turns CDR into a message."""
    result = TopicComparison(topic, len(recorded), len(rerun))
    common = sorted(set(recorded) & set(rerun))
    result.common = len(common)
    last_rerun = max(rerun, default=-1)
    for stamp in set(recorded) - set(rerun):
        if stamp < last_rerun:
            result.missing += 1
        else:
            result.missing_at_end += 1
    result.extra = len(set(rerun) - set(recorded))
    for stamp in common:
        if recorded[stamp] == rerun[stamp]:
            result.identical += 1
            continue
        diffs = field_differences(decode(recorded[stamp]), decode(rerun[stamp]))
        for path, value in diffs.items():
            family = field_family(path)
            result.field_max[family] = max(result.field_max.get(family, 0.0), value)
        where = max(diffs, key=diffs.__getitem__, default='')
        diff = diffs.get(where, 0.0)
        if diff > result.max_difference or not result.max_difference_field:
            result.max_difference, result.max_difference_field = diff, where
        if diff > tolerance:
            result.differing += 1
            result.differing_stamps_ns.append(stamp)
            if result.first_differing_stamp_ns is None:
                result.first_differing_stamp_ns = stamp
    return result


def format_comparisons(comparisons: Mapping[str, TopicComparison] | Iterable[TopicComparison],
                       tolerance: float = 0.0) -> str:
    """The per-topic table a person reads: stamps in common, how many differ and by how much."""
    items = list(comparisons.values()) if isinstance(comparisons, Mapping) else list(comparisons)
    lines = [f'{"topic":<28} {"common":>7} {"differ":>7} {"max diff":>10}  '
             f'{"first differing":>15}  bag-only rerun-only  field of the max difference']
    for c in items:
        first = '-' if c.first_differing_stamp_ns is None else \
            f'{c.first_differing_stamp_ns * 1e-9:.3f} s'
        bag_only = f'{c.missing}+{c.missing_at_end}'
        lines.append(f'{c.topic:<28} {c.common:>7} {c.differing:>7} {c.max_difference:>10.3g}  '
                     f'{first:>15}  {bag_only:>8} {c.extra:>10}  {c.max_difference_field or "-"}')
    for c in items:
        if c.field_max:
            moved = ', '.join(f'{name} {value:.3g}' for name, value in c.largest_fields())
            lines.append(f'{c.topic}: largest differences by field: {moved}')
    lines.append(f'(differ: beyond tolerance {tolerance:g}; bag-only: holes + after the '
                 f'rerun\'s last stamp)')
    return '\n'.join(lines)
