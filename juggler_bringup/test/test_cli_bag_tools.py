"""`juggler replay` and `juggler repair` as a user meets them: checked topics, readable output."""

from __future__ import annotations

from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from juggler_bringup import cli
from juggler_bringup.bag_writer import BagWriter


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    with BagWriter(tmp_path / 'bag') as writer:
        writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
        for k in range(5):
            msg = JointState(name=['joint1'], position=[0.1 * k])
            msg.header.stamp.nanosec = 2_000_000 * k
            writer.write('/joint_states', serialize_message(msg), 2_000_000 * k)
    return tmp_path / 'bag'


def test_replay_of_a_topic_the_bag_lacks_lists_its_topics(bag: Path, capsys):
    assert cli.main(['replay', str(bag), '--topics', '/joint_states', '/ball/states']) == 2
    err = capsys.readouterr().err
    assert '/ball/states not in' in err
    assert '/joint_states  [sensor_msgs/msg/JointState]' in err


def test_replay_lists_the_bags_topics(bag: Path, capsys):
    assert cli.main(['replay', str(bag), '--list']) == 0
    assert capsys.readouterr().out.strip() == '/joint_states  [sensor_msgs/msg/JointState]'


def test_replay_of_something_that_is_no_bag_is_a_clear_error(tmp_path: Path, capsys):
    assert cli.main(['replay', str(tmp_path / 'nothing')]) == 2
    assert 'neither a bag folder nor an .mcap file' in capsys.readouterr().err


def test_repair_prints_a_summary(bag: Path, capsys):
    assert cli.main(['repair', str(bag)]) == 0
    out = capsys.readouterr().out
    assert 'RepairReport' not in out
    assert 'was complete; rebuilt' in out and '5 messages on 1 topics' in out
    assert '/joint_states         5' in out
