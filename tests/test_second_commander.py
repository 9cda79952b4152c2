"""A second program publishing torques on /joint_torque_cmd is refused, counted and reported, and
the arm moves as without it: the lockstep ground truth is bit-identical to an undisturbed run."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from juggler_bringup import launcher
from juggler_bringup.bag_analysis.reading import read_bag

pytestmark = pytest.mark.integration

SIM_SECONDS = 3.0
INTRUDER = Path(__file__).with_name('second_commander.py')


def run(tmp: Path, name: str, domain: int) -> subprocess.Popen:
    cmd = [sys.executable, '-m', 'juggler_bringup.cli', 'run', 'one_ball', '--duration',
           str(SIM_SECONDS), '--domain-id', str(domain), '--record', str(tmp / name),
           '--record-topics', '/sim/ball_truth', '/sim/impacts', '/diagnostics',
           '--log-dir', str(tmp / f'{name}_logs')]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def sim_diagnostics(bag: Path) -> dict[str, str]:
    """The simulator's last published counters."""
    values: dict[str, str] = {}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/diagnostics']
        for conn, _, raw in reader.messages(connections=conns):
            for status in reader.deserialize(raw, conn.msgtype).status:
                if status.name.endswith('juggler_sim'):
                    values = {v.key: v.value for v in status.values}
    return values


def test_a_second_commander_is_refused_and_changes_nothing(tmp_path: Path):
    plain = run(tmp_path, 'plain', launcher.free_domain_id())
    out, _ = plain.communicate(timeout=600)
    assert plain.returncode == 0, out[-3000:]

    domain = launcher.free_domain_id()
    attacked = run(tmp_path, 'attacked', domain)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    intruder = subprocess.Popen([sys.executable, str(INTRUDER), '600'], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        out, _ = attacked.communicate(timeout=600)
    finally:
        intruder.terminate()
        intruder_out, _ = intruder.communicate(timeout=30)
    assert attacked.returncode == 0, out[-3000:]

    diag = sim_diagnostics(tmp_path / 'attacked')
    refused = int(diag.get('rejected/second_commander', 0))
    assert refused > 100, (diag, intruder_out[-2000:])
    assert int(diag.get('second_commander_publishers', 0)) == 1, diag
    log = (tmp_path / 'attacked_logs' / 'juggler_sim.log').read_text()
    assert '/second_commander (gid ' in log

    plain, attacked = read_bag(tmp_path / 'plain'), read_bag(tmp_path / 'attacked')
    truth_a, impacts_a = plain.truth, plain.impacts
    truth_b, impacts_b = attacked.truth, attacked.impacts
    assert [(i.t, i.body) for i in impacts_a] == [(i.t, i.body) for i in impacts_b]
    (ta, pa, va), (tb, pb, vb) = truth_a[0].arrays(), truth_b[0].arrays()
    assert ta.size == tb.size == int(SIM_SECONDS * 500) + 1
    np.testing.assert_array_equal(pa, pb)
    np.testing.assert_array_equal(va, vb)
