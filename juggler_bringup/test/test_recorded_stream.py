"""The recorder's intake rules: a resent stamped message is written once, nothing past the end."""

from __future__ import annotations

import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool

from juggler_bringup.recorded_stream import StreamFilter, is_stamped, raw_stamp_ns
from juggler_msgs.msg import BallStateArray


def truth(ns: int, x: float = 0.0) -> bytes:
    msg = BallStateArray()
    msg.header.stamp = Time(sec=ns // 10**9, nanosec=ns % 10**9)
    msg.header.frame_id = f'world{x}'
    return serialize_message(msg)


def test_stamp_is_read_from_the_raw_bytes():
    assert raw_stamp_ns(truth(2_000_000)) == 2_000_000
    assert raw_stamp_ns(truth(15 * 10**9 + 7)) == 15 * 10**9 + 7
    clock = serialize_message(Clock(clock=Time(sec=3, nanosec=4)))
    assert raw_stamp_ns(clock) == 3 * 10**9 + 4
    with pytest.raises(ValueError, match='at least 12 bytes'):
        raw_stamp_ns(b'\x00\x01\x00\x00')


def test_stamped_types_are_those_that_begin_with_a_header_or_a_time():
    assert is_stamped(BallStateArray.get_fields_and_field_types().values())
    assert is_stamped(Clock.get_fields_and_field_types().values())
    assert not is_stamped(Bool.get_fields_and_field_types().values())


def test_a_repeat_is_dropped_and_counted_a_new_stamp_is_not():
    f = StreamFilter()
    f.add_topic('/sim/ball_truth', True)
    kept = [f.keep('/sim/ball_truth', m) for m in
            (truth(0), truth(2_000_000), truth(2_000_000), truth(4_000_000), truth(4_000_000, 1))]
    assert kept == [True, True, False, True, True]
    assert f.dropped == {('/sim/ball_truth', 'repeat'): 1}


def test_an_unstamped_topic_keeps_its_repeats():
    f = StreamFilter(end_ns=0)
    f.add_topic('/flag', False)
    data = serialize_message(Bool(data=True))
    assert [f.keep('/flag', data) for _ in range(3)] == [True] * 3
    assert not f.dropped


def test_messages_stamped_after_the_end_are_dropped_and_counted():
    f = StreamFilter(end_ns=4_000_000)
    f.add_topic('/ball/states', True)
    kept = [f.keep('/ball/states', truth(ns)) for ns in range(0, 10_000_001, 2_000_000)]
    assert kept == [True, True, True, False, False, False]
    assert f.dropped == {('/ball/states', 'after_end'): 3}
    assert '/ball/states after_end 3' in f.summary()
