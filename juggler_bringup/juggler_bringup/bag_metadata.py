"""rosbag2 ``metadata.yaml`` (version 9) and the QoS profiles stored in it.

Core module (no rclpy). The layout is the one rosbag2 Jazzy writes for MCAP storage, so that
``ros2 bag info``, ``rosbags`` and Foxglove read our bags. QoS policies are stored by name
(``keep_last``, ``reliable``, ...), as metadata version 9 does; the MCAP channel metadata
``offered_qos_profiles`` holds the same list dumped to a YAML string.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    'INFINITE_DURATION',
    'METADATA_FILE',
    'METADATA_VERSION',
    'BagInfo',
    'QosProfile',
    'TopicInfo',
    'dump_qos_profiles',
    'load_metadata',
    'parse_qos_profiles',
    'write_metadata',
]

METADATA_FILE = 'metadata.yaml'
METADATA_VERSION = 9
# RMW_DURATION_INFINITE (INT64_MAX ns) as rosbag2 writes it.
INFINITE_DURATION = {'sec': 9223372036, 'nsec': 854775807}

_POLICIES = {
    'history': ('system_default', 'keep_last', 'keep_all', 'unknown'),
    'reliability': ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available'),
    'durability': ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available'),
    'liveliness': ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic',
                   'unknown', 'best_available'),
}


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile, as rosbag2 stores it (policy names lower case)."""

    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline: dict[str, int] = field(default_factory=lambda: dict(INFINITE_DURATION))
    lifespan: dict[str, int] = field(default_factory=lambda: dict(INFINITE_DURATION))
    liveliness: str = 'automatic'
    liveliness_lease_duration: dict[str, int] = field(
        default_factory=lambda: dict(INFINITE_DURATION))
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for policy, allowed in _POLICIES.items():
            if getattr(self, policy) not in allowed:
                raise ValueError(
                    f'QoS {policy} {getattr(self, policy)!r} is not one of {allowed}')

    @classmethod
    def from_dict(cls, item: dict[str, Any]) -> QosProfile:
        """Build from a metadata dict; integer policies (metadata version <= 8) are mapped."""
        values = dict(item)
        for policy, allowed in _POLICIES.items():
            value = values.get(policy, 'system_default')
            if isinstance(value, int):
                value = allowed[value] if 0 <= value < len(allowed) else 'unknown'
            values[policy] = str(value).lower()
        known = {k: v for k, v in values.items() if k in cls.__dataclass_fields__}
        return cls(**known)


def dump_qos_profiles(profiles: list[QosProfile]) -> str:
    """The YAML string of MCAP channel metadata ``offered_qos_profiles``."""
    if not profiles:
        return ''
    return yaml.safe_dump([asdict(p) for p in profiles], sort_keys=False).strip()


def parse_qos_profiles(value: str | list[dict[str, Any]] | None) -> list[QosProfile]:
    """Parse ``offered_qos_profiles`` from metadata.yaml (list) or MCAP metadata (string)."""
    if not value:
        return []
    items = yaml.safe_load(value) if isinstance(value, str) else value
    if not isinstance(items, list):
        raise ValueError(f'offered_qos_profiles must be a list of profiles, got {items!r}')
    return [QosProfile.from_dict(item) for item in items]


@dataclass
class TopicInfo:
    """A topic of a bag: name, type, offered QoS, hash and message count."""

    name: str
    type: str
    offered_qos_profiles: list[QosProfile] = field(default_factory=list)
    type_description_hash: str = ''
    serialization_format: str = 'cdr'
    message_count: int = 0

    def to_metadata(self) -> dict[str, Any]:
        return {
            'topic_metadata': {
                'name': self.name,
                'type': self.type,
                'serialization_format': self.serialization_format,
                'offered_qos_profiles': [asdict(p) for p in self.offered_qos_profiles],
                'type_description_hash': self.type_description_hash,
            },
            'message_count': self.message_count,
        }


@dataclass
class BagInfo:
    """Everything ``metadata.yaml`` says about a (single-file) bag."""

    relative_file_path: str
    topics: list[TopicInfo] = field(default_factory=list)
    starting_time_ns: int = 0
    duration_ns: int = 0
    custom_data: dict[str, str] = field(default_factory=dict)
    ros_distro: str = 'jazzy'

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics)

    def topic(self, name: str) -> TopicInfo:
        for topic in self.topics:
            if topic.name == name:
                return topic
        raise KeyError(f'topic {name!r} is not in the bag; it has {[t.name for t in self.topics]}')

    def to_metadata(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping."""
        return {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': self.duration_ns},
            'starting_time': {'nanoseconds_since_epoch': self.starting_time_ns},
            'message_count': self.message_count,
            'topics_with_message_count': [t.to_metadata() for t in self.topics],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.relative_file_path],
            'files': [{
                'path': self.relative_file_path,
                'starting_time': {'nanoseconds_since_epoch': self.starting_time_ns},
                'duration': {'nanoseconds': self.duration_ns},
                'message_count': self.message_count,
            }],
            'custom_data': dict(self.custom_data) or None,
            'ros_distro': self.ros_distro,
        }

    def to_yaml(self) -> str:
        return yaml.safe_dump({'rosbag2_bagfile_information': self.to_metadata()},
                              sort_keys=False)


def write_metadata(bag_dir: Path, info: BagInfo) -> Path:
    """Write ``bag_dir/metadata.yaml`` atomically (temp file, then rename)."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_suffix('.yaml.tmp')
    tmp.write_text(info.to_yaml(), encoding='utf-8')
    tmp.replace(path)
    return path


def load_metadata(bag_dir: Path) -> BagInfo:
    """Read ``bag_dir/metadata.yaml`` (versions 5-9)."""
    path = Path(bag_dir) / METADATA_FILE
    if not path.is_file():
        raise FileNotFoundError(f'{path} does not exist: {bag_dir} is not a rosbag2 folder '
                                '(run repair_bag on it if the recorder was killed)')
    doc = yaml.safe_load(path.read_text(encoding='utf-8')) or {}
    meta = doc.get('rosbag2_bagfile_information')
    if not isinstance(meta, dict):
        raise ValueError(f'{path} has no rosbag2_bagfile_information mapping')
    files = meta.get('relative_file_paths') or ['']
    topics = [
        TopicInfo(
            name=t['topic_metadata']['name'],
            type=t['topic_metadata']['type'],
            offered_qos_profiles=parse_qos_profiles(
                t['topic_metadata'].get('offered_qos_profiles')),
            type_description_hash=t['topic_metadata'].get('type_description_hash', ''),
            serialization_format=t['topic_metadata'].get('serialization_format', 'cdr'),
            message_count=int(t.get('message_count', 0)),
        )
        for t in meta.get('topics_with_message_count') or []
    ]
    return BagInfo(
        relative_file_path=files[0],
        topics=topics,
        starting_time_ns=int(meta.get('starting_time', {}).get('nanoseconds_since_epoch', 0)),
        duration_ns=int(meta.get('duration', {}).get('nanoseconds', 0)),
        custom_data={str(k): str(v) for k, v in (meta.get('custom_data') or {}).items()},
        ros_distro=str(meta.get('ros_distro', '')),
    )
