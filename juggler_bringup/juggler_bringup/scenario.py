"""Scenario files: which nodes a run starts and with which parameters (core, no rclpy).

A scenario is a YAML file in ``juggler_bringup/scenarios/``::

    description: one ball dropped above the paddle and juggled
    nodes:
      - {package: juggler_sim, executable: sim, name: juggler_sim}
      - ...
    parameters:            # ROS 2 parameter-file format, written out for --params-file
      /**:
        ros__parameters: {use_sim_time: true}
      juggler_sim:
        ros__parameters: {control_rate: 500.0}

``--param NODE.NAME=VALUE`` overrides land in the same parameter file, so a node started
alone with that file behaves exactly as in the run.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

SCENARIO_DIR = Path(__file__).resolve().parent / 'scenarios'


class ScenarioError(ValueError):
    """A scenario file or override that does not fit; the message says what was expected."""


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    name: str


@dataclass
class Scenario:
    name: str
    description: str
    nodes: list[NodeSpec]
    parameters: dict[str, Any] = field(default_factory=dict)

    def node(self, name: str) -> NodeSpec:
        for n in self.nodes:
            if n.name == name:
                return n
        raise ScenarioError(f'scenario {self.name!r} has no node {name!r}; '
                            f'nodes: {[n.name for n in self.nodes]}')

    def with_executable(self, name: str, package: str, executable: str) -> 'Scenario':
        """The scenario with node ``name`` started from another executable (same name, so the
        same parameters and start gate apply)."""
        if name not in [n.name for n in self.nodes]:
            raise ScenarioError(f'scenario {self.name!r} has no node {name!r}; '
                                f'nodes: {[n.name for n in self.nodes]}')
        out = copy.deepcopy(self)
        out.nodes = [NodeSpec(package, executable, name) if n.name == name else n
                     for n in out.nodes]
        return out

    def without_node(self, name: str) -> 'Scenario':
        """The scenario without node ``name`` (its parameters stay, unused)."""
        self.node(name)
        out = copy.deepcopy(self)
        out.nodes = [n for n in out.nodes if n.name != name]
        return out

    def with_overrides(self, overrides: list[str]) -> 'Scenario':
        """Apply ``NODE.NAME=VALUE`` overrides (VALUE parsed as YAML: 0.5, true, [1, 2])."""
        params = copy.deepcopy(self.parameters)
        for item in overrides:
            key, sep, value = item.partition('=')
            node, dot, pname = key.partition('.')
            if not sep or not dot or not node or not pname:
                raise ScenarioError(f'override {item!r}: expected NODE.NAME=VALUE, '
                                    f'for example juggler_sim.control_rate=500.0')
            if node != '/**':
                self.node(node)
            section = params.setdefault(node, {}).setdefault('ros__parameters', {})
            section[pname] = yaml.safe_load(value)
        return Scenario(self.name, self.description, list(self.nodes), params)

    def with_start_gate(self, extra: Mapping[str, int]) -> 'Scenario':
        """The scenario with ``extra[topic]`` more subscribers to await in the lockstep start gate.

        The simulator starts (``juggler_sim.wait_for_subscribers``, TOPIC:COUNT) once each topic
        has COUNT subscribers in the graph. Every extra subscriber (a recorder, a probe) must be
        counted: otherwise it stands in for a chain node that has not matched yet, and a message
        the chain waits for goes to it alone (seen: a run stalled at t = 2 ms).
        """
        gate: dict[str, int] = {}
        for item in self.parameter('juggler_sim', 'wait_for_subscribers') or []:
            topic, _, count = str(item).rpartition(':')
            gate[topic.lstrip('/')] = int(count)
        for topic, count in extra.items():
            gate[topic.lstrip('/')] = gate.get(topic.lstrip('/'), 0) + int(count)
        params = copy.deepcopy(self.parameters)
        params.setdefault('juggler_sim', {}).setdefault('ros__parameters', {})[
            'wait_for_subscribers'] = [f'{t}:{c}' for t, c in gate.items()]
        return Scenario(self.name, self.description, list(self.nodes), params)

    def with_recorder(self, recorded: Sequence[str] | None = None) -> 'Scenario':
        """The start gate with a recorder in the graph: one more subscriber per recorded topic.

        ``recorded``: the topics the recorder takes (awaited too, so the bag has the start of
        the run); None: all topics (the gate's own topics get one more).
        """
        if recorded is None:
            recorded = [str(item).rpartition(':')[0] for item in
                        self.parameter('juggler_sim', 'wait_for_subscribers') or []]
        return self.with_start_gate({topic: 1 for topic in recorded})

    def parameter(self, node: str, name: str, default: Any = None) -> Any:
        for key in (node, '/**'):
            section = self.parameters.get(key, {}).get('ros__parameters', {})
            if name in section:
                return section[name]
        return default

    def write_params_file(self, path: Path) -> Path:
        path.write_text(yaml.safe_dump(self.parameters, sort_keys=False))
        return path


def available() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob('*.yaml'))


def load(name_or_path: str) -> Scenario:
    path = Path(name_or_path)
    if not path.suffix:
        path = SCENARIO_DIR / f'{name_or_path}.yaml'
    if not path.is_file():
        raise ScenarioError(f'no scenario {name_or_path!r}: expected one of {available()} '
                            f'or a path to a scenario YAML file')
    data = yaml.safe_load(path.read_text()) or {}
    try:
        nodes = [NodeSpec(n['package'], n['executable'], n.get('name', n['executable']))
                 for n in data['nodes']]
    except (KeyError, TypeError) as exc:
        raise ScenarioError(f'{path}: each entry of "nodes" needs package and executable '
                            f'(and optionally name): {exc}') from exc
    names = [n.name for n in nodes]
    if len(set(names)) != len(names):
        raise ScenarioError(f'{path}: node names must be unique, got {names}')
    return Scenario(path.stem, data.get('description', ''), nodes, data.get('parameters', {}))
