"""Benchmarks of running processes: the simulator node against a trivial client, a whole graph.

* ``sim_node_rtf``: the ``juggler_sim`` node in its own process, lockstep, answered by a trivial
  client (zero torque, in this process) -- the floor of the torque-loop cost.
* ``graph_rtf``: a scenario's whole graph, one process per node; real-time factor (sim seconds
  per wall second, after start-up) and the summed resident memory of the node processes.

Medians over repeats; timings on a shared machine are noisy, so compare ratios in one run.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from juggler_bringup import launcher
from juggler_bringup import scenario as scenarios
from juggler_bringup.scenario import NodeSpec
from juggler_interfaces import conversions as conv
from juggler_interfaces import qos
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import JointTorqueCommand


def _rss_mb(pids: list[int]) -> float:
    total_kb = 0
    for pid in pids:
        try:
            for line in Path(f'/proc/{pid}/status').read_text().splitlines():
                if line.startswith('VmRSS:'):
                    total_kb += int(line.split()[1])
        except OSError:
            pass
    return total_kb / 1024.0


def _use_domain(domain_id: int | None) -> dict[str, str]:
    """Environment for the benchmark's processes; this process joins the same domain."""
    env = launcher.isolated_ros_env(domain_id)
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'FASTRTPS_DEFAULT_PROFILES_FILE'):
        os.environ[key] = env[key]
    return env


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (s)."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def sim_node_rtf(sim_seconds: float = 2.0, control_rate: float = 500.0,
                 domain_id: int | None = None) -> float:
    """Real-time factor of the sim node in lockstep against a zero-torque client."""
    env = _use_domain(domain_id)
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / 'params.yaml'
        params.write_text(yaml.safe_dump({'juggler_sim': {'ros__parameters': {
            'control_rate': control_rate, 'startup_delay': 0.3}}}))
        proc = subprocess.Popen(launcher.node_command(
            NodeSpec('juggler_sim', 'sim', 'juggler_sim'), params), env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        context = rclpy.Context()
        rclpy.init(context=context)
        try:
            node = rclpy.create_node('bench_client', context=context)
            pub = node.create_publisher(JointTorqueCommand, 'joint_torque_cmd', qos.COMMAND)
            ticks = int(sim_seconds * control_rate)
            seen: list[float] = []

            def on_state(msg: JointState) -> None:
                seen.append(time.perf_counter())
                pub.publish(conv.torque_command(to_ns(msg.header.stamp), msg.name,
                                                [0.0] * len(msg.name)))

            node.create_subscription(JointState, 'joint_states', on_state, qos.SENSOR)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            deadline = time.monotonic() + 60
            while len(seen) <= ticks and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
            if len(seen) <= ticks:
                raise RuntimeError(f'sim node answered only {len(seen)} of {ticks} ticks')
            return (ticks / control_rate) / (seen[ticks] - seen[0])
        finally:
            rclpy.shutdown(context=context)
            proc.terminate()
            proc.wait(timeout=10)


@dataclass(frozen=True)
class GraphRun:
    """One timed scenario run (everything after the first sim second, start-up excluded)."""

    rtf: float                          # sim seconds per wall second
    rss_mb: float                       # peak summed resident memory of the node processes
    cpu_per_sim_s: dict[str, float]     # each node's CPU seconds (all threads) per sim second


def graph_rtf(scenario_name: str, sim_seconds: float = 10.0, overrides: list[str] | None = None,
              domain_id: int | None = None) -> GraphRun:
    """Time a scenario's graph, one process per node, in lockstep."""
    from juggler_bringup.run_monitor import MonitorThread
    sc = scenarios.load(scenario_name).with_overrides(overrides or [])
    env = _use_domain(domain_id)
    monitor = MonitorThread()
    rss_peak = 0.0
    marks: list[tuple[float, float]] = []
    cpu0: dict[str, float] = {}
    cpu1: dict[str, float] = {}
    try:
        with tempfile.TemporaryDirectory() as tmp, \
                launcher.GraphProcesses(sc, Path(tmp), env) as graph:
            while monitor.node.sim_time < sim_seconds:
                if graph.dead():
                    raise RuntimeError(f'{[p.name for p in graph.dead()]} died; see logs')
                t = monitor.node.sim_time
                if t >= 1.0:
                    if not marks:
                        cpu0 = {p.name: _cpu_seconds(p.process.pid) for p in graph.processes}
                    marks.append((time.monotonic(), t))
                rss_peak = max(rss_peak, _rss_mb([p.process.pid for p in graph.processes]))
                time.sleep(0.2)
            cpu1 = {p.name: _cpu_seconds(p.process.pid) for p in graph.processes}
            marks.append((time.monotonic(), monitor.node.sim_time))
    finally:
        monitor.close()
    (w0, s0), (w1, s1) = marks[0], marks[-1]
    return GraphRun((s1 - s0) / (w1 - w0), rss_peak,
                    {name: (cpu1[name] - cpu0[name]) / (s1 - s0) for name in cpu1})


def main(argv: list[str] | None = None) -> int:
    import argparse
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--graph', default='', help='also run this scenario (e.g. one_ball)')
    parser.add_argument('--graph-seconds', type=float, default=10.0)
    args = parser.parse_args(argv)
    rtfs = [sim_node_rtf() for _ in range(args.repeats)]
    print(f'sim node vs trivial client, lockstep 500 Hz: real-time factor '
          f'{statistics.median(rtfs):.2f} (median of {args.repeats}: '
          f'{", ".join(f"{r:.2f}" for r in rtfs)})')
    if args.graph:
        runs = [graph_rtf(args.graph, args.graph_seconds) for _ in range(args.repeats)]
        print(f'{args.graph} graph, one process per node, lockstep: real-time factor '
              f'{statistics.median(r.rtf for r in runs):.2f}, peak resident memory '
              f'{statistics.median(r.rss_mb for r in runs):.0f} MB (medians of {args.repeats})')
        cpu = {name: statistics.median(r.cpu_per_sim_s[name] for r in runs)
               for name in runs[0].cpu_per_sim_s}
        print(f'CPU seconds per sim second after the first (all threads), median: total '
              f'{sum(cpu.values()):.2f}; '
              + ', '.join(f'{k} {v:.2f}' for k, v in sorted(cpu.items(), key=lambda kv: -kv[1])))
    return 0
