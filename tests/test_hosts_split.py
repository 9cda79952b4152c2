"""One run over three hosts (network namespaces of the run, DDS over veth and a bridge, UDP only)
gives in lockstep the same ground truth as on one host, also when a host's link is cut for 0.5 s
and another's for 3 s mid-run (the run pauses and goes on); the hosts are removed after the run,
and also when the launcher is killed with SIGKILL."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from juggler_bringup.bag_analysis.reading import read_bag

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(os.geteuid() != 0 or shutil.which('ip') is None,
                       reason='network namespaces need root and iproute2'),
]

SIM_SECONDS = 2.0
THREE_HOSTS = (
    "juggler_sim,stereo_camera;stereo_processor,ball_observer;mirror_law,torque_controller"
)


def juggler_run(tmp: Path, name: str, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, '-m', 'juggler_bringup.cli', 'run', 'one_ball', '--duration',
         str(SIM_SECONDS), '--seed', '3', '--record', str(tmp / name), '--record-topics',
         '/sim/ball_truth', '/sim/impacts', '--log-dir', str(tmp / f'{name}_logs'), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def leftovers(run_id: int) -> list[str]:
    names = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    links = subprocess.run(['ip', '-o', 'link', 'show'], capture_output=True, text=True).stdout
    # unique names: a veth's line also names its bridge ('master jgb...')
    return sorted(set(re.findall(rf'\bjg{run_id}h\d+\b', names))
                  | set(re.findall(rf'\bjg[bv]{run_id}(?:h\d+)?\b', links)))


def real_time_factor(out: str) -> float:
    return float(re.findall(r'real-time factor\s+([\d.]+)', out)[-1])


@pytest.fixture(scope='module')
def one_host(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    tmp = tmp_path_factory.mktemp('one_host')
    one = juggler_run(tmp, 'one_host')
    out, _ = one.communicate(timeout=600)
    assert one.returncode == 0, out[-3000:]
    return tmp / 'one_host', out


def assert_same_truth(bag_a: Path, bag_b: Path) -> None:
    run_a, run_b = read_bag(bag_a), read_bag(bag_b)
    truth_a, impacts_a, truth_b, impacts_b = run_a.truth, run_a.impacts, run_b.truth, run_b.impacts
    assert [(i.t, i.body) for i in impacts_a] == [(i.t, i.body) for i in impacts_b]
    (ta, pa, va), (tb, pb, vb) = truth_a[0].arrays(), truth_b[0].arrays()
    assert ta.size == int(SIM_SECONDS * 500) + 1
    np.testing.assert_array_equal(ta, tb)
    np.testing.assert_array_equal(pa, pb)
    np.testing.assert_array_equal(va, vb)


def test_three_hosts_give_the_ground_truth_of_one(one_host: tuple[Path, str], tmp_path: Path):
    three = juggler_run(tmp_path, 'three_hosts', '--hosts', THREE_HOSTS)
    out, _ = three.communicate(timeout=900)
    assert three.returncode == 0, out[-3000:]
    assert leftovers(three.pid) == []
    print(f'real-time factor: one host {real_time_factor(one_host[1]):.3f}, three hosts '
          f'{real_time_factor(out):.3f}')
    assert_same_truth(one_host[0], tmp_path / 'three_hosts')


def sim_time_reached(proc: subprocess.Popen, seconds: float, out: list[str]) -> None:
    """Read the run's progress lines until its sim time passes ``seconds``."""
    for line in proc.stdout:
        out.append(line)
        m = re.search(r'sim time\s+([\d.]+) s', line)
        if m and float(m.group(1)) >= seconds:
            return
    raise AssertionError('the run ended before sim time ' + str(seconds) + ': ' + ''.join(out))


def test_link_cuts_pause_the_run_and_change_nothing(one_host: tuple[Path, str], tmp_path: Path):
    """Vision's link down 0.5 s at sim 0.5 s, control's down 3 s at sim 1.0 s."""
    run = juggler_run(tmp_path, 'cut', '--hosts', THREE_HOSTS)
    out: list[str] = []
    for at, host, seconds in ((0.5, 1, 0.5), (1.0, 2, 3.0)):
        sim_time_reached(run, at, out)
        cut = subprocess.run([sys.executable, '-m', 'juggler_bringup.link_fault', 'cut',
                              str(run.pid), str(host), str(seconds)],
                             capture_output=True, text=True)
        assert cut.returncode == 0, cut.stderr
        print(cut.stdout.strip())
    rest, _ = run.communicate(timeout=900)
    assert run.returncode == 0, (''.join(out) + rest)[-3000:]
    assert leftovers(run.pid) == []
    assert_same_truth(one_host[0], tmp_path / 'cut')


def test_a_killed_launcher_leaves_no_hosts_behind(tmp_path: Path):
    run = subprocess.Popen(
        [sys.executable, '-m', 'juggler_bringup.cli', 'run', 'one_ball', '--duration', '60',
         '--hosts', THREE_HOSTS, '--log-dir', str(tmp_path / 'logs')],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        # all three namespaces, their veths and the bridge: the run is past creating them
        while time.monotonic() < deadline and len(leftovers(run.pid)) < 7:
            time.sleep(0.2)
        assert len(leftovers(run.pid)) == 7, leftovers(run.pid)
    finally:
        # killed whatever the assertion said: a run left going would share its domain with the
        # next tests over shared memory, unseen by free_domain_id (its ports are in the namespaces)
        os.kill(run.pid, signal.SIGKILL)
        run.wait()
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and leftovers(run.pid):
        time.sleep(0.2)
    assert leftovers(run.pid) == []
