"""The fault monitor (juggler_bringup.fault_monitor) beside a lockstep one_ball graph: it finds
the simulator's reset service, hears the paddle strikes the bag holds (none missed once it
hears one, same stamps), drops the balls again on request and writes every node's /diagnostics.

Lockstep, so nothing here depends on the machine's load; the real-time fault trials that use
the monitor are experiments (``juggler experiment faults``, docs/results.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

from juggler_bringup.fault_bag_times import bag_times
from juggler_bringup.fault_monitor import FaultMonitor, read_diagnostics
from juggler_bringup.fault_run import JugglerRun
from juggler_bringup.launcher import isolated_ros_env

pytestmark = pytest.mark.integration

NODES = {'/juggler_sim', '/stereo_camera', '/stereo_processor', '/ball_observer', '/mirror_law',
         '/torque_controller'}


def test_the_monitor_hears_the_strikes_resets_and_logs_diagnostics(tmp_path: Path):
    bag = tmp_path / 'bag'
    run = JugglerRun(['one_ball', '--duration', '4', '--seed', '0', '--record', str(bag),
                      '--record-topics', '/sim/impacts'], tmp_path / 'logs')
    monitor = None
    try:
        monitor = FaultMonitor(isolated_ros_env(run.domain_id()),
                               diagnostics=tmp_path / 'diagnostics.jsonl')
        assert monitor.wait_ready(timeout=120), run.text()[-3000:]
        run.wait_sim(2.5, timeout=600)
        assert monitor.reset(timeout=120) is not None
        rc = run.finish(timeout=900)
    finally:
        if monitor is not None:
            monitor.close()
        if run.proc.poll() is None:
            run.proc.kill()
    assert rc == 0, run.text()[-3000:]
    heard = monitor.events.strikes
    recorded = bag_times(bag).strikes
    assert heard, f'the monitor heard no strike; the bag has {recorded}'
    # every strike from the first one heard on, with its stamp (lockstep: sim time)
    assert [round(t, 4) for t in recorded[-len(heard):]] == heard
    statuses = read_diagnostics(tmp_path / 'diagnostics.jsonl')
    assert NODES <= {s['node'] for s in statuses}
    assert all('cpu_s' in s['values'] for s in statuses)
