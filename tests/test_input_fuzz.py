"""Bad input, tried for real: while one_ball juggles in lockstep, the input fuzzer sends every
node's input topics malformed and out-of-range messages through DDS (juggler_bringup.input_fuzzer).
Every node keeps running, refuses them with counted reasons on /diagnostics, the applied torques
stay within the arm's limits, and the juggle goes on after the fuzz.

Bounded: two rounds of every kind (a few hundred messages), an 8 s sim run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from juggler_bringup import launcher
from juggler_bringup.bag_analysis.reading import read_bag as read_run
from juggler_description.buehgler_kinematics import load_arm_datasheet

pytestmark = pytest.mark.integration

SIM_SECONDS = 8.0
NODES = ('juggler_sim', 'stereo_camera', 'stereo_processor', 'ball_observer', 'mirror_law',
         'torque_controller')


def read_bag(bag: Path) -> tuple[dict[str, dict[str, int]], np.ndarray]:
    """Each node's last rejection counters (reason -> n) and every applied torque (N x 3)."""
    rejected: dict[str, dict[str, int]] = defaultdict(dict)
    efforts = []
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in ('/diagnostics', '/joint_states')]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == '/joint_states':
                if msg.header.frame_id != 'fuzz':      # the simulator's, not the fuzzer's
                    efforts.append(list(msg.effort))
                continue
            for status in msg.status:
                rejected[status.name.lstrip('/')] = {
                    v.key.removeprefix('rejected/'): int(v.value) for v in status.values
                    if v.key.startswith('rejected/')}
    return rejected, np.array(efforts)


def fuzz_report(sent: dict[str, dict[str, int]], rejected: dict[str, dict[str, int]]) -> str:
    lines = []
    for node in NODES:
        kinds = sent.get(node, {})
        lines.append(
            f"{node}: sent {sum(kinds.values())} "
            f"({', '.join(f'{k} {n}' for k, n in sorted(kinds.items()))}); "
            f"refused {sum(rejected.get(node, {}).values())} "
            f"({', '.join(f'{k} {n}' for k, n in sorted(rejected.get(node, {}).items()))})"
        )
    return '\n'.join(lines)


def test_every_node_refuses_bad_input_and_the_juggle_goes_on(tmp_path: Path):
    domain = launcher.free_domain_id()
    run = subprocess.Popen(
        [sys.executable, '-m', 'juggler_bringup.cli', 'run', 'one_ball', '--duration',
         str(SIM_SECONDS), '--domain-id', str(domain), '--record', str(tmp_path / 'bag'),
         '--record-topics', '/diagnostics', '/sim/ball_truth', '/sim/impacts', '/joint_states',
         '--log-dir', str(tmp_path / 'logs')],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    try:
        fuzz = subprocess.run([sys.executable, '-m', 'juggler_bringup.input_fuzzer',
                               '--rounds', '2', '--start-after', '1.0'],
                              env=env, capture_output=True, text=True, timeout=600)
    finally:
        out, _ = run.communicate(timeout=900)
    assert fuzz.returncode == 0, fuzz.stdout[-2000:] + fuzz.stderr[-3000:]
    assert run.returncode == 0, out[-3000:]        # no node died (juggler run exits 1 then)
    result = json.loads(fuzz.stdout.strip().splitlines()[-1])
    sent = result['sent']
    rejected, efforts = read_bag(tmp_path / 'bag')
    report = fuzz_report(sent, rejected)
    print(report)
    (tmp_path / 'fuzz_report.txt').write_text(report + '\n')

    for node in NODES:
        must_refuse = sum(sent[node].values())
        assert sum(rejected.get(node, {}).values()) >= must_refuse, report

    torque_max = np.array(load_arm_datasheet().joints.torque_max)
    assert efforts.shape[0] > SIM_SECONDS * 500 * 0.99
    assert np.all(np.abs(efforts) <= torque_max + 1e-9), np.abs(efforts).max(axis=0)

    run_bag = read_run(tmp_path / 'bag')
    truth, impacts = run_bag.truth, run_bag.impacts
    fuzz_end = result['sim_time_end']
    later = [i for i in impacts if i.body == 'paddle' and i.t > fuzz_end]
    assert fuzz_end < SIM_SECONDS - 1.0 and len(later) >= 1, (fuzz_end, impacts)
    t, p, _ = truth[0].arrays()
    assert t[-1] == pytest.approx(SIM_SECONDS) and p[-1, 2] > 0.1, 'the ball was dropped'
