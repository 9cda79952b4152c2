"""BagWriter output is a rosbag2 MCAP bag that rosbags and the mcap reader both accept."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Image

from juggler_bringup.bag_metadata import QosProfile, load_metadata
from juggler_bringup.bag_reader import BagReader, BagReaderError
from juggler_bringup.bag_repair import repair_bag
from juggler_bringup.bag_writer import BagWriter, BagWriterError
from juggler_bringup.msg_definitions import full_message_definition, type_description_hash
from juggler_msgs.msg import BallState, BallStateArray, ImpactEvent

QOS = [QosProfile(depth=50)]


def _write(bag: Path, n: int = 20) -> None:
    with BagWriter(bag, custom_data={'scenario': 'unit'}) as writer:
        writer.add_topic('/sim/ball_truth', 'juggler_msgs/msg/BallStateArray', QOS)
        writer.add_topic('/sim/impacts', 'juggler_msgs/msg/ImpactEvent', QOS)
        writer.add_topic('/stereo/left/image_raw', 'sensor_msgs/msg/Image', QOS)
        for k in range(n):
            msg = BallStateArray(balls=[BallState(id=k % 2)])
            msg.header.stamp.sec = k
            msg.balls[0].position.z = 0.1 * k
            writer.write('/sim/ball_truth', serialize_message(msg), 10**9 * k)
        writer.write('/sim/impacts', serialize_message(ImpactEvent(ball_id=1, body='paddle')),
                     5 * 10**9)
        image = Image(height=4, width=4, encoding='mono8', step=4, data=bytes(range(16)))
        writer.write('/stereo/left/image_raw', serialize_message(image), 3 * 10**9)


def test_rosbags_reads_and_decodes_custom_types(tmp_path: Path) -> None:
    _write(tmp_path / 'bag')
    with AnyReader([tmp_path / 'bag']) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {'/sim/ball_truth': 20, '/sim/impacts': 1, '/stereo/left/image_raw': 1}
        values = {}
        for conn, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == '/sim/ball_truth':
                values[stamp] = (msg.header.stamp.sec, msg.balls[0].id, msg.balls[0].position.z)
            elif conn.topic == '/sim/impacts':
                assert (msg.ball_id, msg.body) == (1, 'paddle')
            else:
                assert bytes(msg.data) == bytes(range(16))
        assert values[7 * 10**9] == (7, 1, pytest.approx(0.7))
        qos = reader.connections[0].ext.offered_qos_profiles[0]
        assert (qos.depth, qos.reliability.name) == (50, 'RELIABLE')


def test_mcap_layout_is_rosbag2s(tmp_path: Path) -> None:
    _write(tmp_path / 'bag')
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == 22
        assert summary.chunk_indexes and all(c.compression == 'zstd'
                                             for c in summary.chunk_indexes)
        schemas = {s.name: s for s in summary.schemas.values()}
        schema = schemas['juggler_msgs/msg/BallStateArray']
        assert schema.encoding == 'ros2msg'
        text = schema.data.decode()
        assert text == full_message_definition('juggler_msgs/msg/BallStateArray')
        for dep in ('std_msgs/Header', 'builtin_interfaces/Time', 'juggler_msgs/BallState',
                    'geometry_msgs/Point', 'geometry_msgs/Vector3'):
            assert f'\n{"=" * 80}\nMSG: {dep}\n' in text
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert yaml.safe_load(channel.metadata['offered_qos_profiles'])[0]['depth'] == 50
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        (record,) = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
        assert yaml.safe_load(record.metadata['serialized_metadata'])['message_count'] == 22
        counts = {}
        for _, channel, _ in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
        assert counts['/sim/ball_truth'] == 20


def test_metadata_yaml(tmp_path: Path) -> None:
    _write(tmp_path / 'bag')
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert (info['version'], info['storage_identifier'], info['ros_distro']) == (9, 'mcap', 'jazzy')
    assert info['relative_file_paths'] == ['bag_0.mcap']
    assert info['message_count'] == 22
    assert info['starting_time']['nanoseconds_since_epoch'] == 0
    assert info['duration']['nanoseconds'] == 19 * 10**9
    assert info['custom_data'] == {'scenario': 'unit'}
    topic = info['topics_with_message_count'][0]['topic_metadata']
    assert topic['serialization_format'] == 'cdr'
    assert topic['offered_qos_profiles'][0]['reliability'] == 'reliable'
    assert topic['type_description_hash'] == type_description_hash(topic['type'])
    assert info['files'][0]['message_count'] == 22


def test_explicit_errors(tmp_path: Path) -> None:
    _write(tmp_path / 'bag')
    with pytest.raises(BagWriterError, match='not empty'):
        BagWriter(tmp_path / 'bag').open()
    with BagWriter(tmp_path / 'other') as writer:
        with pytest.raises(BagWriterError, match='add_topic first'):
            writer.write('/nope', b'', 0)
        writer.add_topic('/a', 'std_msgs/msg/String')
        with pytest.raises(BagWriterError, match='one topic has one type'):
            writer.add_topic('/a', 'std_msgs/msg/Int32')
        with pytest.raises(LookupError, match='no .msg file|not in the ament index'):
            writer.add_topic('/b', 'no_such_pkg/msg/Thing')


KILLED_WRITER = textwrap.dedent('''
    import os, sys
    from juggler_bringup.bag_writer import BagWriter
    writer = BagWriter(sys.argv[1], chunk_size=64 * 1024,
                       custom_data={'apex_set_point': '0,0,0.5'}).open()
    writer.add_topic('/data', 'std_msgs/msg/String')
    for k in range(2100):
        writer.write('/data', b'\\x00\\x01\\x00\\x00' + os.urandom(96), k * 1000)
    os.kill(os.getpid(), 9)
''')


def test_killed_writer_is_repaired(tmp_path: Path) -> None:
    bag = tmp_path / 'killed'
    proc = subprocess.run([sys.executable, '-c', KILLED_WRITER, str(bag)], check=False)
    assert proc.returncode == -9
    with pytest.raises(BagReaderError, match='repair_bag'):
        BagReader(bag).open()
    report = repair_bag(bag, keep_original=True)
    assert report.rewritten and report.stopped_because
    # Everything but the chunk in progress (64 KB ~ 550 messages) survives.
    assert 2100 - 700 < report.message_count < 2100
    with BagReader(bag) as reader:
        assert sum(1 for _ in reader.messages()) == report.message_count
    info = load_metadata(bag)
    assert info.message_count == report.message_count
    assert info.custom_data == {'apex_set_point': '0,0,0.5'}
    assert (bag / 'killed_0.mcap.broken').is_file()
    with AnyReader([bag]) as reader:
        assert reader.message_count == report.message_count
    again = repair_bag(bag)
    assert not again.rewritten and again.message_count == report.message_count
