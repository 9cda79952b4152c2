"""Time stamps: integer nanoseconds are exact, so lockstep compares stamps in nanoseconds."""

from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000


def to_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def from_ns(ns: int) -> Time:
    if ns < 0:
        raise ValueError(f'stamp must be >= 0 ns, got {ns}')
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def sec_to_ns(t: float) -> int:
    return int(round(t * NS_PER_S))
