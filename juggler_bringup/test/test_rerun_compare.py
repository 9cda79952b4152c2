"""The rerun's comparison (stamp by stamp, field by field) and the bag's recorded scenario."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from juggler_bringup import scenario as scenarios
from juggler_bringup.bag_metadata import BagInfo, write_metadata
from juggler_bringup.bag_scenario import scenario_custom_data, scenario_from_bag
from juggler_bringup.cli import recorder_command, run_custom_data
from juggler_bringup.rerun_compare import (
    compare_topic,
    field_differences,
    first_per_stamp,
    format_comparisons,
    header_stamp_ns,
)
from juggler_msgs.msg import BallState, BallStateArray


def joint_state(stamp_ns: int, q: list[float]) -> bytes:
    msg = JointState(name=['joint1', 'joint2', 'joint3'], position=q)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    return serialize_message(msg)


def decode(data: bytes) -> JointState:
    return deserialize_message(data, JointState)


def test_header_stamp_is_read_from_the_cdr_bytes():
    assert header_stamp_ns(joint_state(3_002_000_000, [0.0] * 3)) == 3_002_000_000
    with pytest.raises(ValueError, match='at least 12 bytes'):
        header_stamp_ns(b'\x00\x01\x00')
    with pytest.raises(ValueError, match='encapsulation'):
        header_stamp_ns(b'\x07\x07' + bytes(10))


def test_first_message_of_a_stamp_counts():
    first, resend = joint_state(2_000_000, [1.0, 0, 0]), joint_state(2_000_000, [9.0, 0, 0])
    assert first_per_stamp([first, resend]) == {2_000_000: first}


def test_identical_outputs_compare_equal():
    recorded = {s: joint_state(s, [0.1 * s, 0, 0]) for s in range(0, 10_000_000, 2_000_000)}
    result = compare_topic('/joint_states', recorded, dict(recorded), decode)
    assert result.ok and result.common == result.identical == 5
    assert result.differing == result.missing == result.extra == 0
    assert result.max_difference == 0.0


def test_a_difference_is_found_measured_and_located():
    recorded = {s: joint_state(s, [0.0, 0.0, 0.0]) for s in (2, 4, 6, 8)}
    rerun = dict(recorded)
    rerun[4] = joint_state(4, [0.0, 0.25, 0.0])
    rerun[6] = joint_state(6, [0.0, 0.0, 1e-9])
    del rerun[2]                                 # a hole before the rerun's last stamp
    rerun[10] = joint_state(10, [0.0, 0.0, 0.0])  # the bag has no stamp 10
    result = compare_topic('/joint_states', recorded, rerun, decode, tolerance=1e-6)
    assert not result.ok
    assert (result.common, result.differing, result.missing, result.extra) == (3, 1, 1, 1)
    assert result.max_difference == pytest.approx(0.25)
    assert result.max_difference_field == 'position[1]'
    assert result.first_differing_stamp_ns == 4
    assert result.largest_fields() == [('position[]', 0.25)]
    table = format_comparisons([result], 1e-6)
    assert '/joint_states' in table and 'position[1]' in table


def test_a_cut_off_tail_is_not_a_hole():
    recorded = {s: joint_state(s, [0.0] * 3) for s in (2, 4, 6)}
    result = compare_topic('t', recorded, {2: recorded[2], 4: recorded[4]}, decode)
    assert result.ok and result.missing == 0 and result.missing_at_end == 1


def test_structure_that_differs_is_an_infinite_difference():
    a, b = BallStateArray(), BallStateArray(balls=[BallState(id=1)])
    diffs = field_differences(a, b)
    assert diffs and all(math.isinf(v) for v in diffs.values())
    assert all(path.startswith('balls') for path in diffs)


def test_the_bag_remembers_nodes_and_parameters(tmp_path: Path):
    sc = scenarios.load('one_ball').with_overrides(['ball_observer.process_noise=2.5'])
    write_metadata(tmp_path, BagInfo('bag_0.mcap', custom_data=run_custom_data(sc)))
    back, source = scenario_from_bag(tmp_path)
    assert source == 'the parameters recorded in the bag'
    assert back.nodes == sc.nodes and back.parameters == sc.parameters
    assert back.parameter('ball_observer', 'process_noise') == 2.5


def test_an_old_bag_falls_back_to_its_scenario_file_and_says_so(tmp_path: Path):
    write_metadata(tmp_path, BagInfo('bag_0.mcap', custom_data={'scenario': 'one_ball',
                                                                 'seed': '7'}))
    sc, source = scenario_from_bag(tmp_path)
    assert 'CURRENT scenario file' in source and sc.parameter('juggler_sim', 'seed') == 7
    write_metadata(tmp_path, BagInfo('bag_0.mcap'))
    with pytest.raises(scenarios.ScenarioError, match='neither its parameters nor its scenario'):
        scenario_from_bag(tmp_path)


def test_recorded_parameters_survive_the_recorder_command_line():
    """The JSON goes through `-p custom_data:=[...]` as YAML single-quoted strings."""
    import yaml
    sc = scenarios.load('wall')
    data = run_custom_data(sc) | {'quote': "it's"}
    argv = recorder_command(Path('runs/x'), data)
    value = next(a for a in argv if a.startswith('custom_data:='))
    items = yaml.safe_load(value.removeprefix('custom_data:='))
    back = dict(item.split('=', 1) for item in items)
    assert back == data
    assert back['parameters'] == scenario_custom_data(sc)['parameters']
