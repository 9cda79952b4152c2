"""The instants a real-time fault run's bag holds: paddle strikes, drops, the arm at rest.

Real-time stamps are wall clock, so they set directly beside the instants of the faults."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

#: the arm counts as at rest once every joint is slower than this for ``REST_FOR_S``
REST_SPEED = 0.05
REST_FOR_S = 0.2


@dataclass
class BagTimes:
    strikes: list[float] = field(default_factory=list)   # wall instants of paddle impacts
    drops: list[float] = field(default_factory=list)
    #: (wall instant, largest joint speed) of every joint state
    speeds: list[tuple[float, float]] = field(default_factory=list)


def bag_times(bag: Path) -> BagTimes:
    from rosbags.highlevel import AnyReader

    from juggler_bringup.bag_analysis.reading import stamp_seconds
    from juggler_bringup.scoring import is_drop, is_strike
    out, previous = BagTimes(), {}
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic in ('/sim/impacts', '/joint_states')]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            t = stamp_seconds(msg.header)
            if conn.topic == '/joint_states':
                out.speeds.append((t, max(abs(float(v)) for v in msg.velocity)))
                continue
            body = str(msg.body)
            if is_strike(body):
                out.strikes.append(t)
            if is_drop(previous.get(msg.ball_id), body):
                out.drops.append(t)
            previous[msg.ball_id] = body
    out.strikes.sort()
    out.speeds.sort()
    return out


def at_rest_after(speeds: list[tuple[float, float]], t: float) -> float | None:
    """First instant after ``t`` from which every joint state for ``REST_FOR_S`` is at rest."""
    since = None
    for ts, speed in speeds:
        if ts < t:
            continue
        if speed >= REST_SPEED:
            since = None
        elif since is None:
            since = ts
        elif ts - since >= REST_FOR_S:
            return since
    return None
