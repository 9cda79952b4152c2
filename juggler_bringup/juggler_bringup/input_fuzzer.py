"""Bad input, tried for real: send every node's input topics malformed and out-of-range messages
through DDS while a graph runs, and say how many of each kind went to which node.

Run beside a running graph, in its ROS domain::

    python -m juggler_bringup.input_fuzzer --rounds 3

Kinds (each sent ``rounds`` times per topic it applies to, 20 ms apart):

``nan``, ``inf``            a float field NaN / +inf
``wrong_length``            arrays whose lengths disagree (3 names, 2 values; ball arrays:
                            one ball id twice)
``wrong_names``             joints the robot does not have
``empty``                   no names and no values (a trajectory topic, ``/ball/states`` and
                            ``/joint_reference``: no tick; their other kinds are one-tick
                            trajectories of the kind's tick)
``huge``                    100,000 values (800 KB)
``far_past`` / ``far_future``  well-formed, stamped 1 ms / 10^6 s (the run is at a few s)
``repeated``                an exact copy of the newest real message of the topic
``out_of_order``            an exact copy of an older real message (100 messages back)
images (one complete stereo frame per case, stamped 1 ms after the newest real frame):
``bad_step``, ``bad_data_length``, ``size_mismatch`` (image vs camera_info),
``unknown_encoding``, ``nan_projection``, ``huge_image`` (2048 x 2048)

Torque commands are sent under the commander's own id (``/torque_controller``, copied, as an
unauthenticated program can: commander_gate) so they reach the simulator's validation, and once
per round under the fuzzer's own id (refused as a second commander).

Prints one JSON line: ``{"sent": {node: {kind: n}}}``.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
from collections import defaultdict
from typing import Any, Callable

import rclpy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from juggler_interfaces import qos, topics
from juggler_interfaces.conversions import set_stamp
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import (
    BallMeasurement,
    BallMeasurementArray,
    BallState,
    BallStateArray,
    BallStateTrajectory,
    JointReference,
    JointReferenceTrajectory,
    JointTorqueCommand,
)

HUGE = 100_000
FAR_FUTURE_NS = 10**6 * 10**9
FAR_PAST_NS = 1_000_000
COMMANDER = '/torque_controller'

#: topic -> (message type, the nodes that take it)
TARGETS: dict[str, tuple[type, tuple[str, ...]]] = {
    topics.JOINT_TORQUE_CMD: (JointTorqueCommand, ('juggler_sim',)),
    topics.JOINT_STATES: (JointState, ('torque_controller', 'ball_observer')),
    topics.JOINT_REFERENCE: (JointReferenceTrajectory, ('torque_controller',)),
    topics.BALL_STATES: (BallStateTrajectory, ('mirror_law', 'stereo_processor')),
    topics.BALL_MEASUREMENTS: (BallMeasurementArray, ('ball_observer',)),
    topics.SIM_EXPOSURE_JOINT_STATES: (JointState, ('stereo_camera',)),
    topics.SIM_EXPOSURE_BALL_TRUTH: (BallStateArray, ('stereo_camera',)),
}
#: a trajectory type (one message a frame) -> the per-tick type it carries, and its field
PER_TICK: dict[type, tuple[type, str]] = {
    JointReferenceTrajectory: (JointReference, 'points'),
    BallStateTrajectory: (BallStateArray, 'states'),
}
IMAGE_KINDS = ('bad_step', 'bad_data_length', 'size_mismatch', 'unknown_encoding',
               'nan_projection', 'huge_image')
JOINT_NAMES = ['joint1', 'joint2', 'joint3']


# --- malformed messages ----------------------------------------------------------------------
def _named(cls: type, fields: tuple[str, ...], kind: str, stamp: int, names: list[str]) -> Any:
    """A joint-space message (JointState, JointReference, JointTorqueCommand) of ``kind``."""
    n = len(names)
    values = {f: [0.1] * n for f in fields}
    msg_names = list(names)
    if kind == 'nan':
        values[fields[0]][1] = math.nan
    elif kind == 'inf':
        values[fields[0]][0] = math.inf
    elif kind == 'wrong_length':
        values = {f: [0.1] * (n - 1) for f in fields}
    elif kind == 'wrong_names':
        msg_names = [f'not_{x}' for x in names]
    elif kind == 'empty':
        msg_names, values = [], {f: [] for f in fields}
    elif kind == 'huge':
        msg_names = [f'j{i}' for i in range(HUGE)]
        values = {f: [0.0] * HUGE for f in fields}
    msg = cls(name=msg_names, **values)
    set_stamp(msg.header.stamp, stamp)
    return msg


def _balls(cls: type, kind: str, stamp: int) -> Any:
    """A BallStateArray or BallMeasurementArray of ``kind``."""
    def one(i: int, x: float = 0.0) -> Any:
        if cls is BallStateArray:
            b = BallState(id=i, status=BallState.STATUS_TRACKING)
            b.position.x, b.position.z, b.velocity.z = x, 1.0, 0.0
            if kind == 'inf':
                b.velocity.z = math.inf
            return b
        m = BallMeasurement(id=i)
        m.position.x, m.position.z = x, 1.0
        m.position_covariance = [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6]
        if kind == 'inf':
            m.position_covariance = [math.inf] * 9
        return m

    items = [one(0, math.nan if kind == 'nan' else 0.0)]
    if kind == 'huge':
        items = [one(i) for i in range(HUGE // 10)]
    elif kind == 'wrong_length':     # for an array of balls: the same ball id twice
        items = [one(0), one(0)]
    msg = cls(balls=items) if cls is BallStateArray else cls(measurements=items)
    set_stamp(msg.header.stamp, stamp)
    return msg


def malformed(topic: str, kind: str, stamp: int) -> Any | None:
    """The ``kind`` message for ``topic``, or None when the kind does not apply; a trajectory
    topic's is a one-tick trajectory of the ``kind`` tick (``empty``: no tick at all)."""
    wire, _ = TARGETS[topic]
    if wire not in PER_TICK:
        return _malformed_tick(wire, kind, stamp)
    cls, field = PER_TICK[wire]
    tick = None if kind == 'empty' else _malformed_tick(cls, kind, stamp)
    if tick is None and kind != 'empty':
        return None
    msg = wire()
    set_stamp(msg.header.stamp, FAR_PAST_NS if kind == 'far_past' else
              FAR_FUTURE_NS if kind == 'far_future' else stamp)
    setattr(msg, field, [] if tick is None else [tick])
    return msg


def _malformed_tick(cls: type, kind: str, stamp: int) -> Any | None:
    """The ``kind`` message of type ``cls`` (one tick's), or None when the kind does not apply."""
    if kind in ('far_past', 'far_future'):
        stamp = FAR_PAST_NS if kind == 'far_past' else FAR_FUTURE_NS
        kind = 'well_formed'
    if cls in (BallStateArray, BallMeasurementArray):
        if kind in ('wrong_names', 'empty'):
            return None              # no joint names; an empty array is a valid "no ball"
        return _balls(cls, kind, stamp)
    fields = {JointState: ('position', 'velocity', 'effort'),
              JointReference: ('position', 'velocity', 'acceleration'),
              JointTorqueCommand: ('effort',)}[cls]
    msg = _named(cls, fields, kind, stamp, JOINT_NAMES)
    if cls is JointTorqueCommand:
        msg.header.frame_id = COMMANDER
    return msg


def stereo_frame(kind: str, stamp: int, real: dict[str, Any]) -> dict[str, Any]:
    """Both images and both camera_info of one frame, made bad by ``kind``."""
    out = {}
    for side in ('left', 'right'):
        info = copy.deepcopy(real[f'{side}_info'])
        set_stamp(info.header.stamp, stamp)
        w, h = info.width, info.height
        img = Image(width=w, height=h, encoding='mono8', step=w, data=bytes(w * h))
        img.header = copy.deepcopy(info.header)
        if kind == 'bad_step':
            img.step = w - 1
        elif kind == 'bad_data_length':
            img.data = bytes(w * h // 2)
        elif kind == 'size_mismatch':
            img.width, img.step, img.data = w // 2, w // 2, bytes(w // 2 * h)
        elif kind == 'unknown_encoding':
            img.encoding = 'yuv_martian'
        elif kind == 'nan_projection':
            info.p = [math.nan] * 12
        elif kind == 'huge_image':
            img.width = img.height = img.step = 2048
            img.data = bytes(2048 * 2048)
        out[f'{side}_image'], out[f'{side}_info'] = img, info
    return out


NAMED_KINDS = ('nan', 'inf', 'wrong_length', 'wrong_names', 'empty', 'huge', 'far_past',
               'far_future')


# --- the run ---------------------------------------------------------------------------------
class Fuzzer:
    def __init__(self, node: rclpy.node.Node) -> None:
        self.node = node
        self.sim_ns = 0
        self.sent: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
        self.history: dict[str, list[Any]] = defaultdict(list)   # real messages seen
        self.pubs = {t: node.create_publisher(cls, t, qos.SENSOR if cls is not JointTorqueCommand
                                              and cls is not JointReferenceTrajectory
                                              else qos.COMMAND)
                     for t, (cls, _) in TARGETS.items()}
        self.image_pubs = {f'{s}_{k}': node.create_publisher(
            Image if k == 'image' else CameraInfo,
            getattr(topics, f'{s.upper()}_{"IMAGE" if k == "image" else "CAMERA_INFO"}'),
            qos.IMAGE if k == 'image' else qos.SENSOR)
            for s in ('left', 'right') for k in ('image', 'info')}
        node.create_subscription(Clock, topics.CLOCK, self._on_clock, qos.CLOCK)

    def _on_clock(self, msg: Clock) -> None:
        self.sim_ns = to_ns(msg.clock)

    def listen(self) -> None:
        """Keep the newest real messages of each target topic (for repeats, reorders, frames)."""
        def keep(key: str) -> Callable[[Any], None]:
            def cb(msg: Any) -> None:
                if msg.header.frame_id != 'fuzz':
                    self.history[key] = (self.history[key] + [msg])[-200:]
            return cb
        for t, (cls, _) in TARGETS.items():
            self.node.create_subscription(cls, t, keep(t), qos.SENSOR)
        for side in ('left', 'right'):
            self.node.create_subscription(
                CameraInfo,
                getattr(topics, f"{side.upper()}_CAMERA_INFO"),
                keep(f"{side}_info"),
                qos.SENSOR,
            )

    def _count(self, topic: str, kind: str) -> None:
        for node in TARGETS[topic][1]:
            self.sent[node][kind] += 1

    def _publish(self, topic: str, kind: str, msg: Any) -> None:
        if not isinstance(msg, JointTorqueCommand) and hasattr(msg.header, 'frame_id') \
                and not msg.header.frame_id:
            msg.header.frame_id = 'fuzz'
        self.pubs[topic].publish(msg)
        self._count(topic, kind)

    def round(self, spin: Callable[[float], None]) -> None:
        # off the 2 ms tick grid, just ahead of the run: never a stamp a real message has
        now = self.sim_ns + 1_000_001
        for topic in TARGETS:
            for kind in NAMED_KINDS:
                msg = malformed(topic, kind, now)
                if msg is not None:
                    self._publish(topic, kind, msg)
                    spin(0.02)
            seen = self.history.get(topic, [])
            if len(seen) > 100:
                for kind, msg in (('repeated', seen[-1]), ('out_of_order', seen[-100])):
                    self.pubs[topic].publish(msg)
                    self._count(topic, kind)
                    spin(0.02)
        own = malformed(topics.JOINT_TORQUE_CMD, 'well_formed', now)
        own.header.frame_id = '/input_fuzzer'
        self.pubs[topics.JOINT_TORQUE_CMD].publish(own)
        self._count(topics.JOINT_TORQUE_CMD, 'second_commander')
        for kind in IMAGE_KINDS:
            left, right = self.history.get('left_info'), self.history.get('right_info')
            if left and right:
                real = {'left_info': left[-1], 'right_info': right[-1]}
                stamp = to_ns(left[-1].header.stamp) + 1_000_001
            else:   # none seen yet: a plausible calibrated 640 x 480 pair
                info = CameraInfo(width=640, height=480)
                info.p = [700.0, 0.0, 320.0, 0.0, 0.0, 700.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0]
                real, stamp = {'left_info': info, 'right_info': copy.deepcopy(info)}, now
            frame = stereo_frame(kind, stamp, real)
            for key, msg in frame.items():
                self.image_pubs[key].publish(msg)
            self.sent['stereo_processor'][kind] += 1
            spin(0.05)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--start-after', type=float, default=0.5,
                        help='sim seconds to wait before the first round')
    args = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node('input_fuzzer')
    fuzzer = Fuzzer(node)

    def spin(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=max(0.0, end - time.monotonic()))

    while fuzzer.sim_ns < args.start_after * 1e9:
        spin(0.1)
    fuzzer.listen()   # after the start gate: the fuzzer never stands in for a chain node
    spin(1.0)
    for _ in range(args.rounds):
        fuzzer.round(spin)
        spin(0.5)
    print(json.dumps({'sent': {n: dict(k) for n, k in fuzzer.sent.items()},
                      'sim_time_end': fuzzer.sim_ns * 1e-9}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
