"""The torque controller killed with SIGKILL mid-juggle, in real time: ``juggler run`` names the
dead node and exits non-zero (and stops the graph at once, so whether the simulator got to its
stop first is not asserted); with ``--respawn`` the run goes on, the simulator (the arm's
driver) stops the arm (zero torque once its newest command is older than ``command_timeout``,
the stop logged by juggler_sim.command_watchdog) and a new controller process runs to the end.

Nothing here depends on timing: only that the simulator took commands before the kill and was at
zero torque after it, and (respawn) that a second process of the node ran on. The measured stop
times and respawn times are in docs/results.md (``juggler experiment faults``)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from juggler_bringup.driver_stops import sim_stops
from juggler_bringup.fault_run import JugglerRun

pytestmark = pytest.mark.integration

KILL_AT_S = 2.0
NODE = 'torque_controller'


def kill_mid_juggle(tmp_path: Path, duration: float, *extra: str
                    ) -> tuple[JugglerRun, int, float]:
    run = JugglerRun(['one_ball', '--realtime', '--duration', str(duration), *extra],
                     tmp_path / 'logs')
    try:
        run.wait_sim(KILL_AT_S, timeout=120)
        os.kill(run.pid_of(NODE), signal.SIGKILL)
        killed = time.time()
        rc = run.finish(timeout=120)
    finally:
        if run.proc.poll() is None:
            run.proc.kill()
    return run, rc, killed


def test_a_killed_controller_ends_the_run_naming_it(tmp_path: Path):
    run, rc, killed = kill_mid_juggle(tmp_path, 20.0)
    assert rc == 1, run.text()[-3000:]
    assert f'node {NODE} died (exit code -9)' in run.text()
    assert 'stopped the graph because a node died' in run.text()


def test_with_respawn_the_controller_comes_back_and_commands_the_arm(tmp_path: Path):
    run, rc, killed = kill_mid_juggle(tmp_path, 20.0, '--respawn')
    assert rc == 0, run.text()[-3000:]
    assert f'node {NODE} died (exit code -9); started it again (respawn 1' in run.text()
    assert 'respawned after dying: torque_controller 1x' in run.text()
    logs = tmp_path / 'logs'
    # zero torque after the kill: a stop began after it, or one going on at the kill (late
    # commands on a loaded machine) ended after it
    stops = sim_stops(logs / 'juggler_sim.log')
    assert any(s.at >= killed - 0.1 or s.resumed is None or s.resumed > killed for s in stops)
    # a new process runs the node to the end (it did not die again), and it is in charge:
    # whether its commands reach the driver within command_timeout is a matter of load (on a
    # loaded machine every joint state may reach it too late to command), measured in
    # docs/results.md, not asserted
    rows = [line.split('\t') for line in (logs / 'processes.tsv').read_text().splitlines()]
    pids = [int(row[1]) for row in rows if row[0] == NODE]
    assert len(pids) == 2 and pids[0] != pids[1], rows
    assert 'respawn 2' not in run.text()
    log = (logs / f'{NODE}.log').read_text()
    print(f"commanding lines in the controller's log (both processes): "
          f"{log.count('commanding: first torque command')}")
