"""Read serialized messages back from a rosbag2 MCAP bag with the ``mcap`` library.

Core module (no rclpy). For decoded messages use ``rosbags.highlevel.AnyReader`` (as
:mod:`juggler_bringup.bag_analysis` does); this reader hands out the CDR bytes, in log-time
order, with the topic's type and offered QoS: what a player needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import BinaryIO, Iterable, Iterator

from mcap.exceptions import McapError
from mcap.reader import McapReader, make_reader

from .bag_metadata import METADATA_FILE, TopicInfo, load_metadata, parse_qos_profiles

__all__ = ['BagMessage', 'BagReader', 'BagReaderError', 'find_storage_file']


class BagReaderError(RuntimeError):
    """The bag cannot be read as asked."""


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: topic, type, receive (log) and send times, CDR bytes."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


def find_storage_file(bag: str | Path) -> Path:
    """The ``.mcap`` file of a bag folder (as metadata.yaml names it) or ``bag`` itself."""
    path = Path(bag)
    if path.is_file() and path.suffix == '.mcap':
        return path
    if not path.is_dir():
        raise BagReaderError(f'{path} is neither a bag folder nor an .mcap file')
    if (path / METADATA_FILE).is_file():
        name = load_metadata(path).relative_file_path
        if name and (path / name).is_file():
            return path / name
    files = sorted(path.glob('*.mcap'))
    if len(files) != 1:
        raise BagReaderError(
            f'bag folder {path} should hold exactly one .mcap file, it holds {len(files)}')
    return files[0]


class BagReader:
    """Reads one MCAP bag; use as a context manager."""

    def __init__(self, bag: str | Path) -> None:
        self.path = find_storage_file(bag)
        self.bag_dir = self.path.parent
        self._file: BinaryIO | None = None
        self._reader: McapReader | None = None
        self.topics: dict[str, TopicInfo] = {}
        self.start_time_ns = 0
        self.end_time_ns = 0
        self.custom_data: dict[str, str] = {}

    def open(self) -> BagReader:
        self._file = open(self.path, 'rb')  # noqa: SIM115 - closed in close()
        self._reader = make_reader(self._file)
        try:
            summary = self._reader.get_summary()
        except (McapError, EOFError, ValueError):
            summary = None
        if summary is None or summary.statistics is None:
            self.close()
            raise BagReaderError(
                f'{self.path} has no readable summary (was the recorder killed?); run '
                f'juggler_bringup.bag_repair.repair_bag({str(self.bag_dir)!r}) first')
        stats = summary.statistics
        self.start_time_ns, self.end_time_ns = stats.message_start_time, stats.message_end_time
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            self.topics[channel.topic] = TopicInfo(
                name=channel.topic,
                type=schema.name if schema else '',
                offered_qos_profiles=parse_qos_profiles(
                    channel.metadata.get('offered_qos_profiles')),
                type_description_hash=channel.metadata.get('topic_type_hash', ''),
                serialization_format=channel.message_encoding,
                message_count=stats.channel_message_counts.get(channel.id, 0),
            )
        if (self.bag_dir / METADATA_FILE).is_file():
            self.custom_data = load_metadata(self.bag_dir).custom_data
        return self

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
        self._file = None
        self._reader = None

    def __enter__(self) -> BagReader:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Yield messages in log-time order, optionally only those of ``topics``."""
        if self._reader is None:
            raise BagReaderError(f'bag {self.path} is not open; use it in a with block')
        wanted = None if topics is None else list(topics)
        if wanted is not None:
            unknown = sorted(set(wanted) - set(self.topics))
            if unknown:
                raise BagReaderError(
                    f'topics {unknown} are not in {self.path}; it has {sorted(self.topics)}')
        for schema, channel, message in self._reader.iter_messages(
                topics=wanted, log_time_order=True):
            yield BagMessage(channel.topic, schema.name if schema else '',
                             message.log_time, message.publish_time, message.data)
