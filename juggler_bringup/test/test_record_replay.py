"""Recorder and player as real processes against a graph-like load (own ROS domain)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from bringup_helpers import HERE, make_ros_env, start
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from juggler_bringup.bag_reader import BagReader
from juggler_bringup.bag_repair import repair_bag

pytestmark = pytest.mark.integration

LOAD_SECONDS = 3.0
LOAD_TOPICS = ['/stereo/left/image_raw', '/stereo/right/image_raw', '/stereo/left/camera_info',
               '/stereo/right/camera_info', '/joint_states', '/sim/ball_truth', '/ball/states',
               '/joint_torque_cmd', '/clock']


def _recorder(env: dict[str, str], bag: Path, log: Path, *params: str) -> subprocess.Popen:
    args = ['-m', 'juggler_bringup.recorder_node', '--ros-args', '-p', f'bag_dir:={bag}']
    for param in params:
        args += ['-p', param]
    return start(env, *args, log=log)


def _stop(proc: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 20.0) -> int:
    proc.send_signal(sig)
    return proc.wait(timeout=timeout)


def _run_load(env: dict[str, str], seconds: float = LOAD_SECONDS) -> dict[str, int]:
    out = subprocess.run([sys.executable, str(HERE / 'load_publisher.py'), str(seconds)],
                         env=env, capture_output=True, text=True, timeout=60, check=False)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert 'counts' in result, f'load publisher failed: {result} {out.stderr[-2000:]}'
    return result['counts']


@pytest.fixture(scope='module')
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, int], dict]:
    """One recording of the full load: (bag, publisher counts, env)."""
    tmp = tmp_path_factory.mktemp('record')
    env = make_ros_env(tmp)
    bag = tmp / 'load'
    recorder = _recorder(env, bag, tmp / 'recorder.log', 'all:=true')
    try:
        counts = _run_load(env)
    finally:
        assert _stop(recorder) == 0, (tmp / 'recorder.log').read_text()[-3000:]
    return bag, counts, env


def test_no_message_lost_at_graph_rates(recorded: tuple[Path, dict[str, int], dict]) -> None:
    bag, counts, _ = recorded
    assert counts['/stereo/left/image_raw'] >= 0.9 * 62.5 * LOAD_SECONDS
    assert counts['/sim/ball_truth'] == int(LOAD_SECONDS * 500)
    with BagReader(bag) as reader:
        in_bag = {t: reader.topics[t].message_count for t in LOAD_TOPICS}
    assert in_bag == counts


def test_bag_reads_back_with_rosbags_and_mcap(recorded: tuple[Path, dict[str, int], dict]) -> None:
    bag, counts, _ = recorded
    with AnyReader([bag]) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        assert {t: by_topic[t].msgcount for t in LOAD_TOPICS} == counts
        conn = by_topic['/sim/ball_truth']
        heights = [reader.deserialize(raw, conn.msgtype).balls[0].position.z
                   for _, _, raw in reader.messages(connections=[conn])]
        assert heights == [float(k) for k in range(counts['/sim/ball_truth'])]
        image_conn = by_topic['/stereo/left/image_raw']
        _, _, raw = next(reader.messages(connections=[image_conn]))
        image = reader.deserialize(raw, image_conn.msgtype)
        assert (image.width, image.height, image.encoding, len(image.data)) == \
            (640, 480, 'mono8', 640 * 480)
    mcap_file = next(bag.glob('*.mcap'))
    with open(mcap_file, 'rb') as f:
        seen: dict[str, int] = {}
        for _, channel, _ in make_reader(f).iter_messages(topics=LOAD_TOPICS):
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
    assert seen == counts


def test_replay_round_trip(recorded: tuple[Path, dict[str, int], dict], tmp_path: Path) -> None:
    bag, counts, env = recorded
    topics = ['/sim/ball_truth', '/stereo/left/image_raw', '/stereo/right/image_raw', '/clock']
    again = tmp_path / 'replayed'
    recorder = _recorder(env, again, tmp_path / 'recorder.log',
                         f'topics:=[{", ".join(topics)}]')
    try:
        player = subprocess.run(
            [sys.executable, '-m', 'juggler_bringup.player_node', str(bag), '--rate', '2',
             '--topics', *topics, '--wait-for-subscribers', '20'],
            env=env, capture_output=True, text=True, timeout=60, check=False)
        assert player.returncode == 0, player.stderr[-3000:]
    finally:
        assert _stop(recorder) == 0
    with BagReader(bag) as original, BagReader(again) as replayed:
        assert {t: replayed.topics[t].message_count for t in topics} == \
            {t: counts[t] for t in topics}
        first = list(original.messages(['/sim/ball_truth']))
        second = list(replayed.messages(['/sim/ball_truth']))
        assert [m.data for m in first] == [m.data for m in second]
        # Played at rate 2: the replayed span is half the recorded one (the first quarter is
        # left out: the first samples may wait for the reader side of discovery).
        q = len(first) // 4
        span = first[-1].log_time_ns - first[q].log_time_ns
        replayed_span = second[-1].log_time_ns - second[q].log_time_ns
        # Receive times on a loaded 2-core machine jitter by tens of ms, so the test only
        # asks for "clearly faster than real time, not instantaneous"; the timing itself is
        # measured as a benchmark, not here.
        assert 0.3 * span < replayed_span < 0.8 * span
        assert replayed.topics['/sim/ball_truth'].offered_qos_profiles[0].reliability == \
            'reliable'


def test_kill_9_recorder_then_repair(ros_env: dict[str, str], tmp_path: Path) -> None:
    bag = tmp_path / 'killed'
    recorder = _recorder(ros_env, bag, tmp_path / 'recorder.log', 'all:=true',
                         'use_sim_time:=true')
    load = subprocess.Popen([sys.executable, str(HERE / 'load_publisher.py'), '4'],
                            env=ros_env, stdout=subprocess.PIPE, text=True)
    try:
        # Kill while messages flow: halfway through the load (it starts once discovery has
        # matched the recorder), the recorder has been writing chunks for 2 s.
        halfway = load.stdout.readline()
        assert 'halfway' in halfway, f'the load publisher stopped early: {halfway!r}'
        os.kill(recorder.pid, signal.SIGKILL)
        assert recorder.wait(timeout=10) == -signal.SIGKILL
    finally:
        load.wait(timeout=60)
    published = json.loads(load.stdout.read().strip().splitlines()[-1])['counts']
    report = repair_bag(bag)
    assert report.rewritten and report.stopped_because
    assert 0 < report.message_counts['/sim/ball_truth'] < published['/sim/ball_truth']
    assert report.message_counts.get('/stereo/left/image_raw', 0) > 5
    with AnyReader([bag]) as reader:
        conn = next(c for c in reader.connections if c.topic == '/sim/ball_truth')
        stamps = []
        for _, log_time, raw in reader.messages(connections=[conn]):
            msg = reader.deserialize(raw, conn.msgtype)
            stamps.append((log_time, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec))
    assert stamps
    # use_sim_time: receive times come from /clock (sim seconds, not the epoch), close to
    # the stamps (within a second even when the machine is loaded and /clock lags).
    assert all(log < 100 * 10**9 for log, _ in stamps)
    assert all(abs(log - st) <= 1_000_000_000 for log, st in stamps)
