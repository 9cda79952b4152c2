"""``juggler rerun BAG --nodes NODE[,NODE...]``: a bag as the test bench of any part of the graph.

    juggler rerun runs/b1 --nodes stereo_processor,ball_observer          # vision
    juggler rerun runs/b1 --nodes mirror_law                               # the law
    juggler rerun runs/b1 --nodes torque_controller                        # the controller
    juggler rerun runs/b1 --nodes stereo_processor,ball_observer,mirror_law,torque_controller
    juggler rerun runs/b1 --nodes ball_observer --param ball_observer.process_noise=5.0  # what-if

Starts fresh processes of the named nodes (names as in the bag's scenario) with the parameters
the bag recorded (``--param NODE.NAME=VALUE`` overrides them), asks the ROS graph what they
subscribe to and publish (every node of the rerun's own domain, helper nodes included), replays
from the bag every subscribed topic that no rerun node publishes, paced the lockstep way
(:mod:`juggler_bringup.rerun_feeder`), and compares what they publish with what the bag recorded
on the same topics, stamp by stamp (:mod:`juggler_bringup.rerun_compare`).

Exit code 0 when every output topic agrees within ``--tolerance`` (default 0: bit-identical
values), 1 when one differs or has holes, 2 on a usage error. With ``--param`` (a what-if) the
differences are the result: the report says how far the outputs moved, and where the bag has
ground truth (``/sim/ball_truth``) and the rerun republishes ``/ball/states``, the observer's
error against it before (the bag) and after (the rerun); the exit code is then 0 unless the
rerun failed. ``--out DIR`` keeps the rerun as a bag: the original bag with the rerun's outputs
in place of the recorded ones (images left out), which ``juggler analyze`` reads like any run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import launcher
from .bag_metadata import TopicInfo
from .bag_reader import BagReader, BagReaderError
from .bag_scenario import scenario_custom_data, scenario_from_bag
from .rerun_compare import (
    StampedMessages,
    TopicComparison,
    compare_topic,
    first_per_stamp,
    format_comparisons,
)
from .scenario import Scenario, ScenarioError

__all__ = ['RerunResult', 'main', 'rerun']

#: topics that are not data flow between nodes: the feeder drives /clock itself
NOT_DATA = {'/clock', '/rosout', '/parameter_events', '/diagnostics'}
IMAGE_TYPE = 'sensor_msgs/msg/Image'
FEEDER_NAME = 'juggler_rerun'
PROBE_NAME = 'juggler_rerun_probe'


class RerunError(RuntimeError):
    """The rerun could not be done as asked; the message says what was expected."""


@dataclass
class RerunResult:
    nodes: list[str]
    parameters_source: str
    inputs: list[str]
    outputs: list[str]
    not_in_bag: list[str]
    comparisons: dict[str, TopicComparison]
    received: dict[str, StampedMessages] = field(repr=False, default_factory=dict)
    published: dict[str, int] = field(default_factory=dict)
    waits: int = 0
    given_up: dict[str, int] = field(default_factory=dict)
    wall_seconds: float = 0.0

    @property
    def identical(self) -> bool:
        return bool(self.comparisons) and all(c.ok for c in self.comparisons.values())


# -- the graph: which topics the nodes under test read and write ---------------------------------
def _graph_topics(node: Any, own: set[str]) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """{node: subscribed topics}, {node: published topics} of every node but ``own``."""
    subs: dict[str, set[str]] = {}
    pubs: dict[str, set[str]] = {}
    for name, namespace in node.get_node_names_and_namespaces():
        if name in own:
            continue
        key = f'{namespace.rstrip("/")}/{name}'
        subs[key] = {t for t, _ in node.get_subscriber_names_and_types_by_node(name, namespace)}
        pubs[key] = {t for t, _ in node.get_publisher_names_and_types_by_node(name, namespace)}
    return subs, pubs


def discover(node: Any, names: list[str], graph: launcher.GraphProcesses,
             timeout: float = 90.0, settle: float = 3.0
             ) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """The topics of the started nodes, once every one is up and its endpoints stopped changing.

    Endpoints are discovered one by one (a loaded machine shows a node seconds before its
    subscriptions), so each named node must also show a data topic it reads and one it writes
    before the graph counts as settled; :func:`rerun` checks the graph again after the feed.
    """
    deadline = time.monotonic() + timeout
    last, stable_since, up = None, time.monotonic(), set()
    while time.monotonic() < deadline:
        dead = graph.dead()
        if dead:
            p = dead[0]
            raise RerunError(f'node {p.name} exited (code {p.process.returncode}) at start; last '
                             f'lines of {p.log_path}:\n{p.tail()}')
        subs, pubs = _graph_topics(node, {PROBE_NAME, FEEDER_NAME})
        up = {k.rsplit('/', 1)[1] for k in subs
              if subs[k] - NOT_DATA and pubs.get(k, set()) - NOT_DATA}
        state = (sorted((k, sorted(v)) for k, v in subs.items()),
                 sorted((k, sorted(v)) for k, v in pubs.items()))
        if state != last:
            last, stable_since = state, time.monotonic()
        elif set(names) <= up and time.monotonic() - stable_since >= settle:
            return subs, pubs
        time.sleep(0.2)
    raise RerunError(f'nodes {names} did not all come up within {timeout} s '
                     f'(up: {sorted(up)}; see the logs in {graph.log_dir})')


# -- the rerun -----------------------------------------------------------------------------------
def rerun(bag: Path, nodes: list[str], overrides: list[str] | None = None, *,
          tolerance: float = 0.0, out: Path | None = None, log_dir: Path | None = None,
          stall_timeout: float = 5.0, withhold: list[str] | None = None,
          progress: Any = None) -> RerunResult:
    """Rerun ``nodes`` on ``bag``'s inputs and compare their outputs with the bag's.

    ``withhold``: inputs not to replay (what a node does without them; the old replay_check
    withheld /joint_states from the observer without saying so).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import deserialize_message

    from .rerun_feeder import RerunFeeder, inputs_in_stamp_order
    from .ros_bag_support import message_class, wait_until

    say = progress or (lambda line: None)
    bag = Path(bag)
    sc, source = scenario_from_bag(bag)
    sc = sc.with_overrides(list(overrides or []))
    specs = [sc.node(name) for name in nodes]
    under_test = Scenario(sc.name, f'rerun of {nodes} on {bag}', specs, sc.parameters)
    with BagReader(bag) as reader:
        bag_topics: dict[str, TopicInfo] = dict(reader.topics)

    env = launcher.isolated_ros_env(None)
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'FASTRTPS_DEFAULT_PROFILES_FILE'):
        if key in env:
            os.environ[key] = env[key]
    log_dir = log_dir or Path(tempfile.mkdtemp(prefix='juggler-rerun-'))
    say(f'rerun of {", ".join(nodes)} (parameters: {source}); domain {env["ROS_DOMAIN_ID"]}, '
        f'logs in {log_dir}')
    context = rclpy.Context()
    rclpy.init(context=context)
    stop = threading.Event()
    try:
        with launcher.GraphProcesses(under_test, log_dir, env) as graph:
            probe = rclpy.create_node(PROBE_NAME, context=context)
            subs, pubs = discover(probe, nodes, graph)
            probe.destroy_node()
            subscribed = set().union(*subs.values()) - NOT_DATA
            produced = set().union(*pubs.values()) - NOT_DATA
            wanted = sorted(subscribed - produced - set(withhold or []))
            inputs = [t for t in wanted if t in bag_topics]
            not_in_bag = [t for t in wanted if t not in bag_topics]
            outputs = sorted(t for t in produced if t in bag_topics)
            if not inputs:
                raise RerunError(f'{nodes} subscribe to none of the bag\'s topics '
                                 f'(they read {sorted(subscribed)})')
            if not outputs:
                raise RerunError(f'{nodes} publish none of the bag\'s topics, nothing to '
                                 f'compare (they publish {sorted(produced)})')
            _check_definitions(bag, bag_topics, inputs + outputs)
            say(f'replaying {inputs}; comparing {outputs}'
                + (f'; not in the bag (never fed): {not_in_bag}' if not_in_bag else ''))
            recorded = _recorded(bag, outputs)
            feeder = RerunFeeder({t: bag_topics[t] for t in inputs},
                                 {t: bag_topics[t] for t in outputs},
                                 {t: recorded[t].keys() for t in outputs}, node_name=FEEDER_NAME,
                                 context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(feeder)
            def spin() -> None:
                while not stop.is_set():
                    executor.spin_once(timeout_sec=0.05)
            spinner = threading.Thread(target=spin, daemon=True)
            spinner.start()
            if not wait_until(feeder.matched, 30.0):
                raise RerunError('the rerun nodes did not match the replayed topics within 30 s')
            time.sleep(0.5)   # the reader side of a match may complete a little later
            stats = feeder.feed(inputs_in_stamp_order(bag, inputs), stall_timeout=stall_timeout)
            if _graph_topics(feeder, {PROBE_NAME, FEEDER_NAME}) != (subs, pubs):
                raise RerunError('the nodes\' topics changed during the rerun (discovery had '
                                 'not finished when the feed started); run it again')
            stop.set()
            spinner.join(timeout=5)
            executor.remove_node(feeder)
            received = {t: dict(v) for t, v in feeder.received.items()}
            feeder.destroy_node()
    finally:
        stop.set()
        rclpy.try_shutdown(context=context)

    decoders = {t: (lambda data, cls=message_class(bag_topics[t].type):
                    deserialize_message(data, cls)) for t in outputs}
    comparisons = {t: compare_topic(t, recorded[t], received[t], decoders[t], tolerance)
                   for t in outputs}
    result = RerunResult(nodes, source, inputs, outputs, not_in_bag, comparisons, received,
                         stats.published, stats.waits, stats.given_up, stats.wall_seconds)
    if out is not None:
        write_rerun_bag(bag, out, result, bag_topics, under_test)
    return result


def _check_definitions(bag: Path, topics: dict[str, TopicInfo], names: list[str]) -> None:
    """Refuse topics recorded with another definition of their type than the installed one:
    the nodes could not read them (a changed .msg since the bag was recorded)."""
    from .msg_definitions import type_description_hash
    changed = [f'{name} [{topics[name].type}]' for name in names
               if topics[name].type_description_hash
               and topics[name].type_description_hash != type_description_hash(topics[name].type)]
    if changed:
        raise RerunError(f'{bag} recorded {", ".join(changed)} with another definition of the '
                         f'type than the one installed now (type hash differs): the nodes cannot '
                         f'read or compare them; record the bag again')


def _recorded(bag: Path, topics: list[str]) -> dict[str, StampedMessages]:
    per_topic: dict[str, list[bytes]] = {t: [] for t in topics}
    with BagReader(bag) as reader:
        for message in reader.messages(topics):
            per_topic[message.topic].append(message.data)
    return {t: first_per_stamp(v) for t, v in per_topic.items()}


def write_rerun_bag(bag: Path, out: Path, result: RerunResult, topics: dict[str, TopicInfo],
                    sc: Scenario) -> Path:
    """The bag with the rerun's outputs in place of the recorded ones (images left out)."""
    from .bag_writer import BagWriter
    with BagReader(bag) as reader:
        custom = dict(reader.custom_data)
        custom.update(scenario_custom_data(sc) | {'rerun_of': str(bag),
                                                  'rerun_nodes': ','.join(result.nodes)})
        kept = [t for t, info in topics.items()
                if t not in result.outputs and info.type != IMAGE_TYPE]
        with BagWriter(out, custom_data=custom) as writer:
            for name in kept + result.outputs:
                writer.add_topic(name, topics[name].type, topics[name].offered_qos_profiles)
            for message in reader.messages(kept):
                writer.write(message.topic, message.data, message.log_time_ns,
                             message.publish_time_ns)
            for name in result.outputs:
                for stamp, data in sorted(result.received[name].items()):
                    writer.write(name, data, stamp, stamp)
    return out


# -- the what-if: the observer against ground truth ----------------------------------------------
def observer_errors(bag: Path) -> list[Any]:
    from .bag_analysis import analyze_bag
    return analyze_bag(bag).observer


def format_observer_change(before: list[Any], after: list[Any]) -> list[str]:
    """Observer error to /sim/ball_truth, bag vs rerun, per track."""
    lines = ['observer error to /sim/ball_truth (bag -> rerun):']
    after_by_track = {e.track_id: e for e in after}
    for b in before:
        a = after_by_track.get(b.track_id)
        if a is None:
            lines.append(f'  track {b.track_id}: not in the rerun')
            continue
        verdict = 'closer' if a.position_rms < b.position_rms else \
            'farther' if a.position_rms > b.position_rms else 'unchanged'
        lines.append(f'  track {b.track_id}: position RMS {b.position_rms * 1e3:.3f} -> '
                     f'{a.position_rms * 1e3:.3f} mm ({verdict}), velocity RMS '
                     f'{b.velocity_rms * 100:.2f} -> {a.velocity_rms * 100:.2f} cm/s')
        if b.in_flight_position_rms is not None and a.in_flight_position_rms is not None:
            lines.append(f'    in flight: position RMS {b.in_flight_position_rms * 1e3:.3f} -> '
                         f'{a.in_flight_position_rms * 1e3:.3f} mm, velocity RMS '
                         f'{b.in_flight_velocity_rms * 100:.2f} -> '
                         f'{a.in_flight_velocity_rms * 100:.2f} cm/s')
    return lines


def format_result(result: RerunResult, tolerance: float) -> str:
    lines = [f'replayed {sum(result.published.values())} messages on {len(result.inputs)} '
             f'topics in {result.wall_seconds:.1f} s wall ({result.waits} waits for outputs)']
    if result.given_up:
        lines.append(f'gave up waiting for {sorted(result.given_up)} before the end of the '
                     f'bag (the nodes stopped publishing them at the recorded stamps)')
    lines.append(format_comparisons(result.comparisons, tolerance))
    return '\n'.join(lines)


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(
        prog='juggler rerun', description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag', type=Path, help='bag folder recorded by juggler run --record')
    parser.add_argument('--nodes', required=True, metavar='NODE[,NODE...]',
                        help='the bag scenario\'s node names to rerun')
    parser.add_argument('--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                        help='what-if: parameter override (repeatable)')
    parser.add_argument('--tolerance', type=float, default=0.0,
                        help='largest field difference that still counts as equal (default 0)')
    parser.add_argument('--out', type=Path, metavar='DIR',
                        help='write the rerun as a bag (the bag with the rerun\'s outputs)')
    parser.add_argument('--log-dir', type=Path, help='node logs and the params file')
    parser.add_argument('--withhold', nargs='+', default=[], metavar='TOPIC',
                        help='inputs not to replay (to see what a node does without them)')
    parser.add_argument('--stall-timeout', type=float, default=5.0, metavar='S',
                        help='wall seconds to wait for a recorded output before giving it up')
    return parser


def run_cli(args: argparse.Namespace) -> int:
    nodes = [n for n in args.nodes.split(',') if n]
    what_if = bool(args.param)
    try:
        out = args.out
        truth = False
        with BagReader(args.bag) as reader:
            truth = '/sim/ball_truth' in reader.topics and '/ball/states' in reader.topics
        if what_if and truth and out is None:
            out = Path(tempfile.mkdtemp(prefix='juggler-rerun-bag-')) / 'bag'
        result = rerun(args.bag, nodes, args.param, tolerance=args.tolerance, out=out,
                       log_dir=args.log_dir, stall_timeout=args.stall_timeout,
                       withhold=args.withhold,
                       progress=lambda line: print(line, flush=True))
    except (ScenarioError, RerunError, BagReaderError, FileNotFoundError) as exc:
        print(f'juggler rerun: {exc}', file=sys.stderr)
        return 2
    print(format_result(result, args.tolerance))
    if out is not None:
        print(f'rerun bag: {out}')
        if truth and '/ball/states' in result.outputs:
            print('\n'.join(format_observer_change(observer_errors(args.bag),
                                                   observer_errors(out))))
    if what_if:
        moved = [c.topic for c in result.comparisons.values() if not c.ok]
        print(f'what-if {args.param}: outputs that moved: {moved or "none"}')
        return 0 if result.comparisons and all(c.common for c in result.comparisons.values()) \
            else 1
    print('identical to the bag' if result.identical else
          'DIFFERENT from the bag (see the table)')
    return 0 if result.identical else 1


def main(argv: list[str] | None = None) -> int:
    return run_cli(build_parser().parse_args(argv))


if __name__ == '__main__':
    sys.exit(main())
