"""The simulator and the simulated cameras as real processes, driven by a test client over DDS."""

from __future__ import annotations

import math
import os
import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from graph_helpers import spin_until
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallStateArray, ImpactEvent, JointTorqueCommand

pytestmark = pytest.mark.integration

TICKS = 250            # 0.5 s at 500 Hz
BAD_TICK = 100         # the client sends a NaN torque for this tick
MAX_CAMERA_LAG_NS = 40_000_000   # the client runs at most this far ahead of the camera's frames
#: how far ahead of the joint state it answers the real-time test stamps its command (ns): more
#: than this process can lag on a loaded machine, so the command arrives fresh
LEAD = 500_000_000
#: the real-time test's tick (100 Hz): what it proves holds at any rate, and this process must
#: take every joint state, which a loaded machine may not let it do at 500 Hz
RT_TICK_NS = 10_000_000


def test_lockstep_exchange_with_cameras(start_node, rclpy_node):
    start_node('juggler_sim', 'sim', 'juggler_sim', {
        'startup_delay': 0.5, 'clock_rate': 100.0, 'camera_rate': 60.0,
        'wait_for_subscribers': ['joint_states:1', 'sim/ball_truth:1',
                                 'sim/exposure/joint_states:1', 'sim/exposure/ball_truth:1']})
    start_node('juggler_sim', 'stereo_camera', 'stereo_camera', {'pixel_sigma': 0.0})
    node = rclpy_node
    cmd_pub = node.create_publisher(JointTorqueCommand, 'joint_torque_cmd', qos.COMMAND)
    states: list[int] = []
    truth: list[int] = []
    images: dict[str, list[Image]] = {'left': [], 'right': []}
    infos: dict[str, list[int]] = {'left': [], 'right': []}
    rejected: dict[str, str] = {}

    pending: list[tuple[int, int, list[str]]] = []      # (tick number, stamp, joint names)

    def answer() -> None:
        # The camera is outside the lockstep chain; in the graph the observer's vision_delay
        # bounds how far it lags. Here the client does that: it holds commands back while the
        # newest frame is more than MAX_CAMERA_LAG_NS behind, so the camera's depth-50 input
        # queues cannot overflow however fast the simulator runs.
        newest_frame = min((infos[s][-1] if infos[s] else 0) for s in infos)
        while pending and pending[0][1] - newest_frame <= MAX_CAMERA_LAG_NS:
            tick, stamp, names = pending.pop(0)
            effort = [0.0, math.nan, 0.0] if tick == BAD_TICK else [0.0, 0.0, 0.0]
            cmd_pub.publish(conv.torque_command(stamp, names, effort))

    def on_state(msg: JointState) -> None:
        stamp = to_ns(msg.header.stamp)
        states.append(stamp)
        if len(states) <= TICKS:
            pending.append((len(states), stamp, list(msg.name)))
        answer()

    def on_info(msg: CameraInfo, side: str) -> None:
        infos[side].append(to_ns(msg.header.stamp))
        answer()

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith('juggler_sim'):
                rejected.update({v.key: v.value for v in status.values})

    camera_topics = []
    for side in ('left', 'right'):
        node.create_subscription(Image, f'stereo/{side}/image_raw',
                                 lambda m, s=side: images[s].append(m), qos.SENSOR)
        node.create_subscription(CameraInfo, f'stereo/{side}/camera_info',
                                 lambda m, s=side: on_info(m, s), qos.SENSOR)
        camera_topics += [f'stereo/{side}/image_raw', f'stereo/{side}/camera_info']
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, qos.EVENTS)
    clock: list[int] = []
    node.create_subscription(Clock, '/clock', lambda m: clock.append(to_ns(m.clock)), qos.CLOCK)
    # The camera's first frames go out a few ms after the simulator starts, and a volatile
    # publisher drops what it sends before it has matched a reader: so see the camera's
    # publishers first, and only then subscribe joint_states, which releases the simulator's
    # start gate (joint_states:1; the camera's trigger subscriptions are matched by then).
    assert spin_until(node, lambda: all(node.count_publishers(t) >= 1 for t in camera_topics),
                      timeout=30.0), 'the stereo camera never advertised its topics'
    node.create_subscription(JointState, 'joint_states', on_state, qos.SENSOR)
    node.create_subscription(BallStateArray, 'sim/ball_truth',
                             lambda m: truth.append(to_ns(m.header.stamp)), qos.SENSOR)

    # Different topics may arrive in either order: wait for every stream asserted on below.
    assert spin_until(node, lambda: len(states) > TICKS and len(truth) >= TICKS
                      and 'rejected/bad_command' in rejected
                      and all(len(images[s]) >= 30 and len(infos[s]) >= 30 for s in images),
                      timeout=60.0), \
        f'{len(states)} joint states, {len(images["right"])} images, diagnostics {rejected}'

    # Lockstep: one state per tick, 2 ms apart, none skipped (the NaN tick advanced too).
    assert np.all(np.diff(states[:TICKS + 1]) == 2_000_000)
    assert truth[:TICKS] == states[:TICKS]
    # clock_rate 100 Hz: /clock every fifth tick, from t = 0.
    assert clock[:TICKS // 5] == [k * 10_000_000 for k in range(TICKS // 5)]
    assert rejected['rejected/bad_command'] == '1'
    # 60 Hz frames: first state at or after n/60 s, image and camera_info share the stamp.
    expected = [next(s for s in states if s >= round(n / 60 * 1e9)) for n in range(30)]
    for side in ('left', 'right'):
        assert [to_ns(m.header.stamp) for m in images[side][:30]] == expected
        assert infos[side][:30] == expected
        first = images[side][0]
        assert (first.encoding, first.width, first.height) == ('mono8', 640, 480)
        pixels = np.frombuffer(first.data, np.uint8).reshape(480, 640)
        assert pixels.max() == 255 and (pixels > 128).sum() > 20   # the ball is in view


def test_real_time_is_hardware_like(start_node, rclpy_node):
    """Real time: joint states stamped with the wall clock on one tick grid, no /clock at all,
    the newest command applied until it is command_timeout old (then zero torque), and a tick
    the simulator wakes too late for is a missed cycle: skipped, counted, not waited for (the
    process is frozen with SIGSTOP for 0.3 s, 30 ticks at 100 Hz).

    Nothing here depends on how fast this test process answers (the machine may be loaded):
    the one command is stamped ``LEAD`` ahead of the state it answers, as a controller stamps a
    command with the tick it is for, so it is fresh when it arrives however late this process
    ran; the stamps are checked against the wall clock by the state that arrived soonest."""
    sim = start_node('juggler_sim', 'sim', 'juggler_sim', {
        'lockstep': False, 'use_sim_time': False, 'command_timeout': 0.02, 'startup_delay': 0.2,
        'control_rate': 1e9 / RT_TICK_NS})
    node = rclpy_node
    cmd_pub = node.create_publisher(JointTorqueCommand, 'joint_torque_cmd', qos.COMMAND)
    efforts: list[tuple[int, float]] = []
    received_wall: list[int] = []
    sent: list[int] = []
    diag: dict[str, str] = {}

    def on_state(msg: JointState) -> None:
        stamp = to_ns(msg.header.stamp)
        received_wall.append(time.time_ns())
        efforts.append((stamp, msg.effort[0]))
        if not sent and len(efforts) > 50:       # one command, then silence
            sent.append(stamp + LEAD)
            cmd_pub.publish(conv.torque_command(stamp + LEAD, msg.name, [5.0, 0.0, 0.0]))

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith('juggler_sim'):
                diag.update({v.key: v.value for v in status.values})

    node.create_subscription(JointState, 'joint_states', on_state, qos.SENSOR)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, qos.EVENTS)
    # the simulator's start (imports, MuJoCo, discovery) is not what is timed: wait for it
    assert spin_until(node, lambda: bool(efforts), 120), 'the simulator published no state'
    assert spin_until(node, lambda: bool(sent) and efforts[-1][0] > sent[0] + 300_000_000, 30), \
        f'{len(efforts)} states; the newest minus the command stamp (ns): ' \
        f'{efforts[-1][0] - sent[0] if sent and efforts else None}'
    assert node.count_publishers('/clock') == 0, 'real time publishes no /clock'
    stamps = np.array([t for t, _ in efforts])
    lag = np.array(received_wall) - stamps
    assert np.median(lag) >= 0 and lag.min() < 200_000_000, \
        f'stamps are not the wall clock: receive - stamp {lag.min() * 1e-6:.1f} ms at the least, ' \
        f'{np.median(lag) * 1e-6:.1f} ms median'
    assert np.all((stamps - stamps[0]) % RT_TICK_NS == 0), 'stamps off the 10 ms tick grid'
    applied = [(t, e) for t, e in efforts if sent[0] - LEAD < t <= sent[0] + 20_000_000]
    assert any(e == pytest.approx(5.0) for _, e in applied), 'the command was never applied'
    late = [e for t, e in efforts if t > sent[0] + 40_000_000]
    assert late and all(e == 0.0 for e in late), 'a stale command kept its torque'

    n_before = len(efforts)
    os.kill(sim.pid, signal.SIGSTOP)
    time.sleep(0.3)
    os.kill(sim.pid, signal.SIGCONT)
    resumed = time.monotonic()
    assert spin_until(node, lambda: len(efforts) > n_before + 20
                      and int(diag.get('missed_cycles', 0)) > 0
                      and time.monotonic() - resumed > 1.5, 30), \
        f'{len(efforts) - n_before} states since the freeze; simulator diagnostics {diag}'
    gaps = np.diff([t for t, _ in efforts[n_before - 1:]])
    assert gaps.max() >= 250_000_000, 'the frozen ticks were published late instead of skipped'
    assert int(diag['missed_cycles']) >= 20, diag
    assert int(diag['stale_command_zero_torque']) > 0, diag
    # how long after its instant each exposure tick's trigger went out: within its period
    age = diag.get('age_ms/trigger_sent', '').split()
    assert age[:1] == ['p50'] and float(age[1]) < RT_TICK_NS * 1e-6, diag


#: the scheduled-kick test's ball: just above the home paddle, falling, struck at ~31 ms
KICK_BALL = [-0.45, 0.12, 0.10, 0.0, 0.0, -1.0]
KICK_DV = 0.2          # m/s along x
PHYSICS_STEP = 1e-3    # s (physics_rate 1000 Hz; 2 physics steps per 500 Hz tick)


def test_scheduled_kick_lands_at_its_sim_time(start_node, rclpy_node):
    """A kick scheduled in the simulator (``kick_schedule``: on the rise after the ball's first
    paddle impact, halfway up) lands at t_impact + (1 - 1/sqrt 2) vz / g, at the first physics
    step that starts at or after it: exact to one physics step, inside a tick, however late this
    client answers. A kick asked for over ``sim/perturb_ball`` when the client sees that time in
    /sim/ball_truth lands when the simulator takes the request: a tick or more later.

    The landing time is read from the truth: the tick where vx jumps by the kick, and how far
    the ball moved along x in that tick (semi-implicit Euler: each physics step after the kick
    moves it dt (vx + dv))."""
    start_node('juggler_sim', 'sim', 'juggler_sim', {
        'startup_delay': 0.2, 'camera_rate': 0.0, 'initial_balls': KICK_BALL,
        'kick_schedule': [0.0, 1.0, KICK_DV, 0.0, 0.0]})
    node = rclpy_node
    cmd_pub = node.create_publisher(JointTorqueCommand, 'joint_torque_cmd', qos.COMMAND)
    truth: list[tuple[int, float, float]] = []          # (stamp ns, x, vx) of ball 0
    impacts: list[ImpactEvent] = []

    def on_state(msg: JointState) -> None:
        # slow on purpose: the simulator waits for each command (lockstep), so this client's
        # pace changes when the kick is taken on the old path, never the scheduled one
        time.sleep(0.002)
        cmd_pub.publish(conv.torque_command(to_ns(msg.header.stamp), msg.name, [0.0] * 3))

    def on_truth(msg: BallStateArray) -> None:
        for b in msg.balls:
            if b.id == 0:
                truth.append((to_ns(msg.header.stamp), b.position.x, b.velocity.x))

    node.create_subscription(ImpactEvent, 'sim/impacts', impacts.append, qos.EVENTS)
    node.create_subscription(BallStateArray, 'sim/ball_truth', on_truth, qos.SENSOR)
    node.create_subscription(JointState, 'joint_states', on_state, qos.SENSOR)
    assert spin_until(node, lambda: bool(truth) and truth[-1][0] > 150_000_000, timeout=120.0), \
        f'{len(truth)} truth states'
    paddle = [e for e in impacts if e.ball_id == 0 and e.body == 'paddle']
    assert paddle, f'the ball never met the paddle: {[e.body for e in impacts]}'
    first = paddle[0]
    t_kick = (to_ns(first.header.stamp) * 1e-9
              + (1.0 - 1.0 / math.sqrt(2.0)) * first.ball_velocity_after.z / 9.81)
    stamps = np.array([t for t, _, _ in truth]) * 1e-9
    x = np.array([p for _, p, _ in truth])
    vx = np.array([v for _, _, v in truth])
    jumps = np.flatnonzero(np.diff(vx) > KICK_DV / 2)
    assert jumps.size == 1, f'expected one kick in vx, found {jumps.size}'
    i = int(jumps[0]) + 1            # the first tick after the kick
    dt = stamps[i] - stamps[i - 1]
    assert vx[i] - vx[i - 1] == pytest.approx(KICK_DV, abs=1e-6)
    # x moved dt vx0 + (steps after the kick) * step * dv in that tick
    t_applied = stamps[i] - (x[i] - x[i - 1] - dt * vx[i - 1]) / KICK_DV
    assert 0.0 <= t_applied - t_kick + 1e-9 < PHYSICS_STEP, \
        f'kick scheduled at {t_kick:.5f} s landed at {t_applied:.5f} s'
