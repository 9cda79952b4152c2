"""The scenario a bag was recorded from, kept in its ``custom_data`` (core, no rclpy).

A rerun starts nodes "with the bag's own parameters": the recorder of ``juggler run --record``
stores the graph's nodes and the complete parameter file of the run (after ``--param`` and
``--seed``) as JSON strings in metadata.yaml's ``custom_data``, so a node started alone from
them behaves as it did in the run, even after the scenario file has changed. Bags recorded
before that fall back to the scenario file of their name (``custom_data['scenario']``) and say so.
"""

from __future__ import annotations

import json
from pathlib import Path

from .bag_metadata import load_metadata
from .scenario import NodeSpec, Scenario, ScenarioError
from .scenario import load as load_scenario

__all__ = ['NODES_KEY', 'PARAMETERS_KEY', 'scenario_custom_data', 'scenario_from_bag']

NODES_KEY = 'nodes'
PARAMETERS_KEY = 'parameters'


def scenario_custom_data(sc: Scenario) -> dict[str, str]:
    """``custom_data`` entries that let :func:`scenario_from_bag` rebuild ``sc``."""
    nodes = [{'package': n.package, 'executable': n.executable, 'name': n.name} for n in sc.nodes]
    return {NODES_KEY: json.dumps(nodes, separators=(',', ':')),
            PARAMETERS_KEY: json.dumps(sc.parameters, separators=(',', ':'))}


def scenario_from_bag(bag: str | Path) -> tuple[Scenario, str]:
    """The bag's scenario (nodes + parameters) and where it came from (a sentence)."""
    custom = load_metadata(Path(bag)).custom_data
    name = custom.get('scenario', Path(bag).name)
    if NODES_KEY in custom and PARAMETERS_KEY in custom:
        try:
            nodes = [NodeSpec(n['package'], n['executable'], n['name'])
                     for n in json.loads(custom[NODES_KEY])]
            parameters = json.loads(custom[PARAMETERS_KEY])
        except (ValueError, KeyError, TypeError) as exc:
            raise ScenarioError(f'{bag}: custom_data {NODES_KEY!r} / {PARAMETERS_KEY!r} are not '
                                f'the JSON the recorder writes: {exc}') from exc
        return Scenario(name, f'recorded in {bag}', nodes, parameters), \
            'the parameters recorded in the bag'
    if 'scenario' not in custom:
        raise ScenarioError(f'{bag} records neither its parameters nor its scenario '
                            f'(custom_data has {sorted(custom)}); it was not recorded by '
                            f'`juggler run --record`')
    sc = load_scenario(name)
    seed = custom.get('seed')
    if seed is not None:
        sc = sc.with_overrides([f'juggler_sim.seed={seed}'])
    return sc, (f'the bag has no recorded parameters: the CURRENT scenario file {name!r} '
                f'(seed {seed}), which may differ from the run\'s')
