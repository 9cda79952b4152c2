"""Scenario files and --param overrides (no processes started)."""

import pytest
import yaml

from juggler_bringup import scenario


def write(tmp_path, data):
    path = tmp_path / 'sc.yaml'
    path.write_text(yaml.safe_dump(data))
    return str(path)


BASE = {'description': 'test', 'nodes': [{'package': 'juggler_sim', 'executable': 'sim',
                                          'name': 'juggler_sim'}],
        'parameters': {'juggler_sim': {'ros__parameters': {'control_rate': 500.0}}}}


def test_override_parses_yaml_values(tmp_path):
    sc = scenario.load(write(tmp_path, BASE)).with_overrides(
        ['juggler_sim.control_rate=250', 'juggler_sim.apex=[0.1, 0.2]', '/**.lockstep=false'])
    assert sc.parameter('juggler_sim', 'control_rate') == 250
    assert sc.parameter('juggler_sim', 'apex') == [0.1, 0.2]
    assert sc.parameter('juggler_sim', 'lockstep') is False
    params = yaml.safe_load(sc.write_params_file(tmp_path / 'p.yaml').read_text())
    assert params['juggler_sim']['ros__parameters']['control_rate'] == 250


@pytest.mark.parametrize('bad, complaint', [
    ('control_rate=5', 'expected NODE.NAME=VALUE'),
    ('nobody.x=1', "has no node 'nobody'"),
])
def test_bad_override_says_what_is_expected(tmp_path, bad, complaint):
    with pytest.raises(scenario.ScenarioError, match=complaint):
        scenario.load(write(tmp_path, BASE)).with_overrides([bad])


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(scenario.ScenarioError, match='expected one of'):
        scenario.load('no_such_scenario')


def test_shipped_scenarios_load():
    for name in scenario.available():
        sc = scenario.load(name)
        assert sc.nodes, name


def _gate(sc):
    return {t: int(c) for t, c in (item.rsplit(':', 1) for item in
                                   sc.parameter('juggler_sim', 'wait_for_subscribers'))}


def test_recorder_adds_one_subscriber_per_recorded_topic_to_the_start_gate():
    sc = scenario.load('one_ball')
    gate = _gate(sc)
    assert _gate(sc.with_recorder()) == {t: c + 1 for t, c in gate.items()}
    some = _gate(sc.with_recorder(['/ball/states', '/sim/ball_truth']))
    assert some['ball/states'] == gate['ball/states'] + 1
    assert some['joint_states'] == gate['joint_states']
    assert some['sim/ball_truth'] == 1          # recorded, so awaited: the bag has the start
    assert _gate(sc.with_start_gate({'sim/impacts': 2}))['sim/impacts'] == 2
    assert _gate(scenario.load('one_ball')) == gate     # the scenario itself is unchanged


def test_rt_priorities_follow_the_pipeline(tmp_path):
    """A frame's later stage above its earlier one, the torque loop above the frame chain."""
    from juggler_bringup.launcher import GraphProcesses
    for name in ('one_ball', 'wall'):
        sc = scenario.load(name)
        graph = GraphProcesses(sc, tmp_path, {}, rt_priority=20)
        prio = {n.executable: graph._priority_of(n) for n in sc.nodes}
        law = prio.get('mirror_law', prio.get('wall_law'))
        assert prio['stereo_camera'] < prio['stereo_processor'] < prio['ball_observer'] < law \
            < prio['torque_controller'] == prio['sim'], prio
        assert prio['stereo_camera'] == 20
        assert GraphProcesses(sc, tmp_path, {})._priority_of(sc.nodes[0]) == 0
