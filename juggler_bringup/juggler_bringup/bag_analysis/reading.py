"""Reading a run's bag: ground truth, impacts, observer states, joint states, custom data.

Reads with ``rosbags.highlevel.AnyReader``, which registers our ``juggler_msgs`` types from the
``ros2msg`` schemas stored in the MCAP, so a bag can be read where juggler_msgs is not
installed. Times are the messages' ``header.stamp`` (sim time), not receive times.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from rosbags.highlevel import AnyReader

from ..bag_metadata import METADATA_FILE, load_metadata
from ..scoring import Impact

TRUTH_TOPIC, IMPACTS_TOPIC, STATES_TOPIC = '/sim/ball_truth', '/sim/impacts', '/ball/states'
JOINT_STATES_TOPIC = '/joint_states'
#: juggler_msgs/BallState.status of a track the observer lost (left out of the analysis)
STATUS_LOST = 2
APEX_SET_POINT_KEY = 'apex_set_point'
"""custom_data key of the apex set point: ``"x,y,z"`` (m) or a JSON list."""
WALL_TARGET_KEY = 'wall_target'
"""custom_data key of the wall law's hit-point target: ``"x_bd,y_bd"`` (m)."""


def stamp_seconds(header: Any) -> float:
    """Seconds of a header's stamp (or of a BallState's last_measurement)."""
    stamp = header.stamp if hasattr(header, 'stamp') else header.last_measurement
    return stamp.sec + stamp.nanosec * 1e-9


def per_tick(msg: Any) -> list[Any]:
    """The per-tick messages of a trajectory (a ``BallStateTrajectory``'s ``states``, a
    ``JointReferenceTrajectory``'s ``points``); any other message is its own one tick (so bags
    recorded before the trajectories, one ``BallStateArray`` / ``JointReference`` a tick, read the
    same)."""
    for name in ('states', 'points'):
        ticks = getattr(msg, name, None)
        if ticks is not None:
            return list(ticks)
    return [msg]


def _xyz(v: Any) -> tuple[float, float, float]:
    return (float(v.x), float(v.y), float(v.z))


@dataclass
class Track:
    """One ball's states in arrival order: truth, or an observer track."""

    t: list[float] = field(default_factory=list)
    p: list[tuple[float, float, float]] = field(default_factory=list)
    v: list[tuple[float, float, float]] = field(default_factory=list)
    last_measurement: list[float] = field(default_factory=list)   # observer states only

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, p, v) sorted by time."""
        order = np.argsort(np.asarray(self.t), kind='stable')
        return (np.asarray(self.t)[order], np.asarray(self.p).reshape(-1, 3)[order],
                np.asarray(self.v).reshape(-1, 3)[order])

    def last_measurement_array(self) -> np.ndarray:
        order = np.argsort(np.asarray(self.t), kind='stable')
        return np.asarray(self.last_measurement)[order]


@dataclass
class BagContents:
    """What the analysis reads from a bag."""

    truth: dict[int, Track]
    impacts: list[Impact]       # time order, all balls
    states: dict[int, Track]    # observer tracks by id, lost states left out
    custom: dict[str, str]      # the metadata's custom_data ({} without metadata)


def read_bag(bag: Path) -> BagContents:
    """Truth, impacts, observer states and custom data of ``bag``; it must hold the truth."""
    truth: dict[int, Track] = defaultdict(Track)
    states: dict[int, Track] = defaultdict(Track)
    impacts: list[Impact] = []
    with AnyReader([bag]) as reader:
        topics = {c.topic for c in reader.connections}
        if TRUTH_TOPIC not in topics:
            raise ValueError(f'{bag} has no {TRUTH_TOPIC}; analysis needs the simulator '
                             f'ground truth (topics in the bag: {sorted(topics)})')
        wanted = [c for c in reader.connections
                  if c.topic in (TRUTH_TOPIC, IMPACTS_TOPIC, STATES_TOPIC)]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == IMPACTS_TOPIC:
                impacts.append(Impact(stamp_seconds(msg.header), int(msg.ball_id), str(msg.body),
                                      _xyz(msg.position), _xyz(msg.ball_velocity_before),
                                      _xyz(msg.ball_velocity_after), _xyz(msg.normal),
                                      _xyz(msg.body_velocity)))
                continue
            target = truth if conn.topic == TRUTH_TOPIC else states
            for tick in per_tick(msg):
                t = stamp_seconds(tick.header)
                for ball in tick.balls:
                    if conn.topic == STATES_TOPIC and ball.status == STATUS_LOST:
                        continue
                    track = target[int(ball.id)]
                    track.t.append(t)
                    track.p.append(_xyz(ball.position))
                    track.v.append(_xyz(ball.velocity))
                    if conn.topic == STATES_TOPIC:
                        track.last_measurement.append(stamp_seconds(ball))
    impacts.sort(key=lambda i: i.t)
    custom = load_metadata(bag).custom_data if (bag / METADATA_FILE).is_file() else {}
    return BagContents(truth, impacts, states, custom)


def read_joint_states(bag: str | Path, t0: float = -math.inf, t1: float = math.inf
                      ) -> tuple[np.ndarray, tuple[str, ...], np.ndarray]:
    """(t, joint names, q (n, joints)) of ``/joint_states`` stamped in [t0, t1] (sim time).

    Reads only the messages logged near the window (the recorder logs at sim time), so a
    window of a long bag is cheap. Empty arrays when the bag has no joint states.
    """
    times: list[float] = []
    rows: list[list[float]] = []
    names: tuple[str, ...] = ()
    margin = 1.0
    start = None if math.isinf(t0) else max(0, int((t0 - margin) * 1e9))
    stop = None if math.isinf(t1) else int((t1 + margin) * 1e9)
    with AnyReader([Path(bag)]) as reader:
        wanted = [c for c in reader.connections if c.topic == JOINT_STATES_TOPIC]
        if wanted:
            for conn, _, raw in reader.messages(connections=wanted, start=start, stop=stop):
                msg = reader.deserialize(raw, conn.msgtype)
                t = stamp_seconds(msg.header)
                if t0 <= t <= t1:
                    names = names or tuple(str(n) for n in msg.name)
                    times.append(t)
                    rows.append([float(x) for x in msg.position])
    order = np.argsort(np.asarray(times), kind='stable')
    q = np.asarray(rows, dtype=float).reshape(len(rows), -1)
    return np.asarray(times)[order], names, q[order]


def _numbers(value: str | Sequence[float]) -> list[float]:
    if isinstance(value, str):
        text = value.strip()
        value = json.loads(text) if text.startswith('[') else text.split(',')
    return [float(x) for x in value]


def parse_set_point(value: str | Sequence[float] | None) -> tuple[float, float, float] | None:
    """``(x, y, z)`` from ``"x,y,z"``, a JSON list or a sequence; a lone number is a height."""
    if value is None or value == '':
        return None
    numbers = _numbers(value)
    if len(numbers) == 1:
        return (math.nan, math.nan, numbers[0])
    if len(numbers) != 3:
        raise ValueError(f'apex set point {value!r}: expected x,y,z (or a single height)')
    return (numbers[0], numbers[1], numbers[2])


def parse_wall_target(value: str | Sequence[float] | None) -> tuple[float, float] | None:
    """``(x_bd, y_bd)`` from ``"x,y"``, a JSON list or a sequence."""
    if value is None or value == '':
        return None
    numbers = _numbers(value)
    if len(numbers) != 2:
        raise ValueError(f'wall target {value!r}: expected x_bd,y_bd')
    return (numbers[0], numbers[1])
