"""`juggler run` with a node that crashes on purpose: the run stops, says which node died, exits
non-zero, and leaves no process behind (nodes, nor a helper process of the node that died).

The crashing node (crashing_node.py) is installed into a temporary ament prefix as
``juggler_test_nodes/crasher`` and named by package/executable in a scenario YAML written here
(the drop scenario's simulator + torque controller, plus the crasher), so the launcher resolves
it through the ament index exactly as it resolves the real nodes.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import uuid
from pathlib import Path

import pytest
import yaml

from juggler_bringup import launcher
from juggler_bringup import scenario as scenarios

pytestmark = pytest.mark.integration

HERE = Path(__file__).resolve().parent
JUGGLER = Path(sys.prefix) / 'bin' / 'juggler'
#: the whole run: graph start (discovery ~1-3 s), crash at 0.3 s of sim time, stop (SIGINT grace)
TIMEOUT_S = 90.0


def install_test_package(prefix: Path) -> None:
    """An ament prefix with one package, ``juggler_test_nodes``, executable ``crasher``."""
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    marker.mkdir(parents=True)
    (marker / 'juggler_test_nodes').write_text('')
    lib = prefix / 'lib' / 'juggler_test_nodes'
    lib.mkdir(parents=True)
    exe = lib / 'crasher'
    exe.write_text(f'#!{sys.executable}\nimport runpy\n'
                   f'runpy.run_path({str(HERE / "crashing_node.py")!r}, run_name="__main__")\n')
    exe.chmod(0o755)


def write_scenario(path: Path, helper_pid_file: Path) -> Path:
    drop = scenarios.load('drop')
    data = {
        'description': 'the drop graph plus a node that crashes on purpose',
        'nodes': [{'package': n.package, 'executable': n.executable, 'name': n.name}
                  for n in drop.nodes]
                 + [{'package': 'juggler_test_nodes', 'executable': 'crasher', 'name': 'crasher'}],
        'parameters': {**drop.parameters, 'crasher': {'ros__parameters': {
            'crash_at': 0.3, 'crash_after': 30.0, 'helper': True,
            'helper_pid_file': str(helper_pid_file)}}},
    }
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _proc_status(pid: int) -> dict[str, str]:
    try:
        text = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return {}
    return dict(line.split(':\t', 1) for line in text.splitlines() if ':\t' in line)


def processes_with_marker(marker: str) -> list[tuple[int, str]]:
    """Live processes (not zombies) whose environment holds ``marker``: the run's descendants."""
    found = []
    for entry in Path('/proc').iterdir():
        try:
            if not entry.name.isdigit() or marker.encode() not in (entry / 'environ').read_bytes():
                continue
            cmdline = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode()
        except OSError:
            continue
        if not _proc_status(int(entry.name)).get('State', 'Z').startswith('Z'):
            found.append((int(entry.name), cmdline))
    return found


def test_a_node_that_dies_stops_the_whole_run(tmp_path: Path) -> None:
    assert JUGGLER.is_file(), f'{JUGGLER} missing: run `make test` once to install the workspace'
    prefix = tmp_path / 'prefix'
    install_test_package(prefix)
    helper_pid_file = tmp_path / 'helper.pid'
    scenario = write_scenario(tmp_path / 'crash.yaml', helper_pid_file)
    # every process of the run inherits this variable: how the run's descendants are found
    marker_value = uuid.uuid4().hex
    marker = f'JUGGLER_CRASH_TEST={marker_value}'
    env = dict(os.environ)
    env.pop('ROS_DOMAIN_ID', None)             # the launcher picks a free domain
    env['AMENT_PREFIX_PATH'] = os.pathsep.join([str(prefix), sys.prefix])
    env['JUGGLER_CRASH_TEST'] = marker_value
    log_dir = tmp_path / 'logs'
    out, err = tmp_path / 'run.out', tmp_path / 'run.err'
    with open(out, 'w') as fo, open(err, 'w') as fe:
        run = subprocess.Popen([str(JUGGLER), 'run', str(scenario), '--duration', '60',
                                '--log-dir', str(log_dir)], env=env, stdout=fo, stderr=fe)
    try:
        run.wait(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f'juggler run did not stop within {TIMEOUT_S} s of a node dying; '
                    f'stderr:\n{err.read_text()}')
    finally:
        if run.poll() is None:
            run.send_signal(signal.SIGTERM)
            run.wait(timeout=20)
    # the launcher's children: one per node, each its own process group
    nodes = set(launcher.started_processes(log_dir).values())
    stderr, stdout = err.read_text(), out.read_text()
    report = f'stdout:\n{stdout}\nstderr:\n{stderr}'

    assert run.returncode == 1, report
    assert 'node crasher died (exit code 1)' in stderr, report
    # the log tail is shown, and the crash came from the simulator's clock: the graph ran
    assert 'crashing on purpose at sim time' in stderr, report
    assert 'stopped the graph because a node died' in stderr, report
    # the other nodes were stopped, not reported as dead
    assert 'node juggler_sim died' not in stderr and 'node torque_controller died' not in stderr

    # no orphans once `juggler run` has returned: every node process, every process group and
    # every descendant (the crashed node's helper included) is gone
    assert len(nodes) == 3, f'the launcher started {nodes}; {report}'
    assert helper_pid_file.is_file(), report
    helper = int(helper_pid_file.read_text())
    left = processes_with_marker(marker)
    groups = nodes & launcher.live_process_groups()   # each node led its own group
    for pid, _ in left:                   # leave nothing behind on this machine either
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert helper not in [pid for pid, _ in left], 'the crashed node\'s helper was left behind'
    assert left == [], 'processes of the run left behind'
    assert groups == set(), 'process groups of the run left behind'
    print(f'juggler run stopped; nodes {sorted(nodes)}')
