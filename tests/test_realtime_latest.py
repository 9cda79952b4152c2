"""Real time takes the newest data: the torque controller and the mirror law as real processes,
driven by a test client over DDS.

A real-time node that falls behind (here: frozen with SIGSTOP while its input queues up) must
act on the newest input, not work through the reliable queue's backlog in order: each stale
message costs CPU and its output is too late to matter, so a busy moment would turn into a
latency that never recovers. And a tick's reference from a newer frame replaces the one an
earlier frame's burst gave it.
"""

from __future__ import annotations

import os
import signal
import time

import pytest
from graph_helpers import spin_until
from sensor_msgs.msg import JointState

from juggler_description.buehgler_kinematics import load_arm_datasheet
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateTrajectory, JointReferenceTrajectory, JointTorqueCommand

pytestmark = pytest.mark.integration

REALTIME = {'lockstep': False, 'use_sim_time': False}
MS = 1_000_000
BACKLOG = 40          # messages queued while the node is frozen


def _matched(node, pubs, sub_topic: str, timeout: float = 90.0) -> None:
    assert spin_until(node, lambda: all(p.get_subscription_count() >= 1 for p in pubs)
                      and node.count_publishers(sub_topic) >= 1, timeout), 'not matched'
    spin_until(node, lambda: False, 1.0)     # the reverse direction's match settles


def _frozen(proc, publish) -> None:
    """Publish while the node's process is stopped: it finds everything queued on waking."""
    os.kill(proc.pid, signal.SIGSTOP)
    try:
        time.sleep(0.1)
        publish()
        time.sleep(0.2)
    finally:
        os.kill(proc.pid, signal.SIGCONT)


def _real_time_law(start_node, rclpy_node):
    """A real-time mirror_law process, a ball-state publisher to it and its references."""
    proc = start_node('juggler_control', 'mirror_law', 'mirror_law', REALTIME)
    node = rclpy_node
    states_pub = node.create_publisher(BallStateTrajectory, 'ball/states', qos.SENSOR)
    references = []           # the points of every trajectory, in arrival order
    trajectories: list[JointReferenceTrajectory] = []

    def on_trajectory(msg: JointReferenceTrajectory) -> None:
        trajectories.append(msg)
        references.extend(msg.points)
    node.create_subscription(JointReferenceTrajectory, 'joint_reference', on_trajectory,
                             qos.COMMAND)
    _matched(node, [states_pub], 'joint_reference')
    return proc, node, states_pub, references, trajectories


def _burst(stamps: list[int]) -> BallStateTrajectory:
    """One frame's states of ``stamps`` (no ball: the law waits, one reference per state)."""
    return conv.ball_state_trajectory([(s, []) for s in stamps])


def _reference(stamp: int, names, q, qd, qdd, exposure: int) -> JointReferenceTrajectory:
    """A one-point reference trajectory."""
    return conv.joint_reference_trajectory(
        [conv.joint_reference(stamp, names, q, qd, qdd, exposure)])


def _real_time_controller(start_node, rclpy_node, params=None):
    """A real-time torque_controller process, joint-state and reference publishers to it and
    its torque commands."""
    proc = start_node('juggler_control', 'torque_controller', 'torque_controller',
                      {**REALTIME, **(params or {})})
    node = rclpy_node
    state_pub = node.create_publisher(JointState, 'joint_states', qos.SENSOR)
    ref_pub = node.create_publisher(JointReferenceTrajectory, 'joint_reference', qos.COMMAND)
    commands: list[JointTorqueCommand] = []
    node.create_subscription(JointTorqueCommand, 'joint_torque_cmd', commands.append,
                             qos.COMMAND)
    _matched(node, [state_pub, ref_pub], 'joint_torque_cmd')
    return proc, node, state_pub, ref_pub, commands


def test_controller_uses_the_newer_frames_reference_and_skips_a_backlog(start_node,
                                                                        rclpy_node):
    proc, node, state_pub, ref_pub, commands = _real_time_controller(start_node, rclpy_node)
    names = list(load_arm_datasheet().joints.names)
    q = [0.0, -1.5708, 0.0]
    zero = [0.0, 0.0, 0.0]

    # A tick ahead of the clock (the observer's bursts cover ticks ahead; far enough that the
    # joint state is not too old when a loaded machine lets the controller take it), two
    # frames' references
    tick = node.get_clock().now().nanoseconds + 1500 * MS
    older, newer = tick - 40 * MS, tick - 23 * MS          # the two frames' exposures
    ref_pub.publish(_reference(tick, names, q, zero, zero, older))
    ref_pub.publish(_reference(tick, names, [0.1, -1.5, 0.05], zero, zero, newer))
    spin_until(node, lambda: False, 0.5)
    state_pub.publish(conv.joint_state(tick, names, q, zero, zero))
    assert spin_until(node, lambda: bool(commands), 20), 'no torque command'
    assert to_ns(commands[0].header.stamp) == tick
    assert to_ns(commands[0].source_exposure) == newer, 'the older frame\'s reference was used'

    # A backlog of joint states (ahead of the clock: none is too old to command when taken):
    # only the newest is commanded.
    start = node.get_clock().now().nanoseconds + 1000 * MS
    stamps = [start + k * 2 * MS for k in range(BACKLOG)]
    _frozen(proc, lambda: [state_pub.publish(conv.joint_state(s, names, q, zero, zero))
                           for s in stamps])
    assert spin_until(node, lambda: any(to_ns(c.header.stamp) == stamps[-1] for c in commands),
                      20), 'the newest joint state was not commanded'
    spin_until(node, lambda: False, 1.0)
    late = [to_ns(c.header.stamp) for c in commands[1:]]
    assert late[-1] == stamps[-1]
    # (the first wake-up may find only part of the backlog delivered: a few, not all 40)
    assert len(late) <= 5, f'{len(late)} of {BACKLOG} queued joint states commanded'


def _torque_past_the_newest_reference(start_node, rclpy_node, params=None):
    """Torques for joint states 12 ms and 16 ms past the newest reference (a frame late by
    several ticks) and for the same states with references of their own equal to that
    reference carried on at its constant acceleration: [late 12, late 16], [own 12, own 16]."""
    _, node, state_pub, ref_pub, commands = _real_time_controller(start_node, rclpy_node, params)
    names = list(load_arm_datasheet().joints.names)
    q, qd, qdd = [0.2, -1.3, 0.1], [1.5, -0.8, 0.4], [-6.0, 9.0, 2.0]
    tick = node.get_clock().now().nanoseconds + 1500 * MS

    def carried(dt: float) -> list[list[float]]:
        return [[a + dt * v + 0.5 * dt * dt * c for a, v, c in zip(q, qd, qdd)],
                [v + dt * c for v, c in zip(qd, qdd)], qdd]

    def command(ref_stamp: int, ref, state_stamp: int, dt: float) -> list[float]:
        if ref is not None:
            ref_pub.publish(_reference(ref_stamp, names, *ref, ref_stamp - 20 * MS))
            spin_until(node, lambda: False, 0.5)
        state_pub.publish(conv.joint_state(state_stamp, names, *carried(dt)[:2], [0.0] * 3))
        assert spin_until(node, lambda: any(to_ns(c.header.stamp) == state_stamp
                                            for c in commands), 20), 'no torque command'
        out = next(c for c in commands if to_ns(c.header.stamp) == state_stamp)
        assert to_ns(out.source_exposure) == ref_stamp - 20 * MS
        return list(out.effort)

    late = [command(tick, (q, qd, qdd), tick + 12 * MS, 0.012),
            command(tick, None, tick + 16 * MS, 0.016)]       # the next tick, still no frame
    own = [command(tick + 200 * MS, carried(0.012), tick + 200 * MS, 0.012),
           command(tick + 300 * MS, carried(0.016), tick + 300 * MS, 0.016)]
    return late, own


def test_controller_carries_the_newest_reference_on_through_a_late_frame(start_node,
                                                                         rclpy_node):
    late, own = _torque_past_the_newest_reference(start_node, rclpy_node)
    for k in range(2):
        assert late[k] == pytest.approx(own[k], abs=1e-9), f'late tick {k + 1} is not tracked ' \
            'as the newest reference carried on at its constant acceleration'


def test_controller_without_extrapolation_tracks_the_newest_reference_as_it_is(start_node,
                                                                               rclpy_node):
    late, own = _torque_past_the_newest_reference(start_node, rclpy_node,
                                                  {'extrapolate_reference': False})
    # the states are 12 and 16 ms along the swing from the reference: the PD pulls them back
    assert max(abs(a - b) for a, b in zip(late[0], own[0])) > 1.0


def test_mirror_law_computes_only_the_newest_burst_of_a_backlog(start_node, rclpy_node):
    proc, node, states_pub, references, trajectories = _real_time_law(start_node, rclpy_node)

    # Ten frames' bursts of ball states, each 16 ms after the one before and covering the ticks
    # of the next ones, each in two parts as the observer sends them (the first 2 ticks ahead),
    # all queued at once: one reference trajectory, for the newest burst's two parts.
    t0 = node.get_clock().now().nanoseconds + 500 * MS
    bursts = [[t0 + 16 * MS * f + 2 * MS * k for k in range(12)] for f in range(BACKLOG // 4)]
    _frozen(proc, lambda: [states_pub.publish(_burst(part)) for b in bursts
                           for part in (b[:2], b[2:])])
    delay = 2 * MS      # reference_delay
    newest = bursts[-1]
    assert spin_until(node, lambda: any(to_ns(r.header.stamp) == newest[-1] + delay
                                        for r in references), 20), 'the newest burst is missing'
    spin_until(node, lambda: False, 1.0)
    # one message for what was taken at once (first_points 0: the observer split the burst)
    stamps = [to_ns(r.header.stamp) - delay for r in trajectories[-1].points]
    assert stamps == newest, 'the newest burst is not computed whole, in order'
    # (the first wake-up may find only part of the backlog delivered: a few, not all twenty)
    assert len(trajectories) <= 4, f'{len(trajectories)} trajectories for {2 * len(bursts)} ' \
        'queued parts'


def test_mirror_law_skips_the_states_whose_reference_time_is_past(start_node, rclpy_node):
    proc, node, states_pub, references, _ = _real_time_law(start_node, rclpy_node)

    # One burst, queued while the law is frozen: its first ten ticks' references would be for
    # instants already past when the law takes it, the last ten are ahead of the clock.
    now = node.get_clock().now().nanoseconds
    burst = [now - 1000 * MS + 100 * MS * k for k in range(10)] + \
            [now + 1000 * MS + 2 * MS * k for k in range(10)]
    _frozen(proc, lambda: states_pub.publish(_burst(burst)))
    delay = 2 * MS      # reference_delay
    assert spin_until(node, lambda: any(to_ns(r.header.stamp) == burst[-1] + delay
                                        for r in references), 20), 'the burst is missing'
    spin_until(node, lambda: False, 0.5)
    stamps = [to_ns(r.header.stamp) - delay for r in references]
    assert stamps == burst[10:], 'only the states whose reference is still ahead are computed'
