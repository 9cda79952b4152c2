"""Lockstep makes a run independent of the machine's timing: the same run twice, once beside a
CPU hog, gives bit-identical ball states and ground truth.

This is what lets the graph tests use the issue's thresholds on a loaded CI machine; it broke
once when the observer's published states came to depend on how many joint states had arrived
by the time a frame was processed, and once when a stalled tick's resend put a second copy of
the truth stamped 2 ms into the loaded run's bag. Both bags end at the tick t = duration (the
simulator holds there, the recorder drains and writes nothing stamped later), so the streams
are compared whole, end included.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from juggler_bringup.bag_analysis.reading import read_bag

pytestmark = pytest.mark.integration

SIM_SECONDS = 7.0   # ~9 paddle impacts
HOG = 'import time\nt = time.time()\nwhile time.time() - t < 120: pass\n'


def record(tmp: Path, name: str, *extra: str) -> Path:
    bag = tmp / name
    cmd = [sys.executable, '-m', 'juggler_bringup.cli', 'run', 'one_ball', '--duration',
           str(SIM_SECONDS), '--record', str(bag), '--record-topics', '/ball/states',
           '/sim/ball_truth', '/sim/impacts', '--log-dir', str(tmp / f'{name}_logs'), *extra]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    return bag


def test_same_run_beside_a_cpu_hog_is_bit_identical(tmp_path: Path):
    quiet = record(tmp_path, 'quiet')
    hogs = [subprocess.Popen([sys.executable, '-c', HOG]) for _ in range(2)]
    try:
        # and a resend of every tick topic every 2 s (the stall watchdog's period): each node
        # and the recorder must take each stamp once
        loaded = record(tmp_path, 'loaded', '--param', 'juggler_sim.resend_after=0.0')
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    recorder_log = (tmp_path / 'loaded_logs' / 'recorder.log').read_text()
    assert '/sim/ball_truth repeat' in recorder_log, recorder_log[-2000:]
    a_run, b_run = read_bag(quiet), read_bag(loaded)
    truth_a, impacts_a, states_a = a_run.truth, a_run.impacts, a_run.states
    truth_b, impacts_b, states_b = b_run.truth, b_run.impacts, b_run.states
    assert len(impacts_a) >= 8
    assert sorted(states_a) == sorted(states_b) == [0]
    assert [(i.t, i.body) for i in impacts_a] == [(i.t, i.body) for i in impacts_b]
    # The recorder cuts at the end by header stamp; a state trajectory's is its first tick, and
    # the last frame's burst reaches vision_delay (20 ms) past that frame.
    for a, b, reach in ((truth_a[0], truth_b[0], 0.0), (states_a[0], states_b[0], 0.02)):
        (ta, pa, va), (tb, pb, vb) = a.arrays(), b.arrays()
        assert ta.size > 0.9 * SIM_SECONDS * 500
        assert ta[-1] <= SIM_SECONDS + reach
        np.testing.assert_array_equal(ta, tb)
        np.testing.assert_array_equal(pa, pb)
        np.testing.assert_array_equal(va, vb)
