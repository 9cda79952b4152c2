"""With ``--rt-priority`` the launcher supervises under SCHED_FIFO 1 (so a node that dies is
noticed and started again while the graph takes the CPU), and its children do not inherit it:
a node gets its own priority, the recorder (``add``) the normal policy at nice -10.

Run in a child process that makes itself the supervisor, so this test process stays normal;
the children are ``sleep`` processes started through GraphProcesses as nodes are."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from juggler_bringup.launcher import EXTRA_NICE

CHILD = r'''
import json, os, sys
from pathlib import Path
from juggler_bringup import launcher
from juggler_bringup import scenario as scenarios

launcher.supervise_at_rt_priority()
graph = launcher.GraphProcesses(scenarios.load('drop'), Path(sys.argv[1]), dict(os.environ),
                                rt_priority=7)
graph._start('node', ['sleep', '30'], 7)
graph.add('recorder', ['sleep', '30'])
graph._start('plain', ['sleep', '30'])
try:
    out = {'self': [os.sched_getscheduler(0), os.sched_getparam(0).sched_priority]}
    for p in graph.processes:
        pid = p.process.pid
        out[p.name] = [os.sched_getscheduler(pid), os.sched_getparam(pid).sched_priority,
                       os.getpriority(os.PRIO_PROCESS, pid)]
    print(json.dumps(out))
finally:
    graph.stop(grace_s=1.0)
'''


@pytest.mark.skipif(os.geteuid() != 0, reason='SCHED_FIFO needs CAP_SYS_NICE (root here)')
def test_the_supervisor_is_fifo_1_and_its_children_get_their_own_policy(tmp_path):
    done = subprocess.run([sys.executable, '-c', CHILD, str(tmp_path)], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    assert seen['self'] == [os.SCHED_FIFO, 1]
    assert seen['node'][:2] == [os.SCHED_FIFO, 7]
    # launcher.EXTRA_NICE, relative to the nice value this test runs at
    assert seen['recorder'] == [os.SCHED_OTHER, 0, max(-20, os.nice(0) + EXTRA_NICE)]
    assert seen['plain'][:2] == [os.SCHED_OTHER, 0]
