"""Write rosbag2 folders with MCAP storage, as rosbag2_storage_mcap does.

Core module (no rclpy): messages arrive already CDR-serialized (from a raw subscription or
``rclpy.serialization.serialize_message``). A bag is a folder holding ``metadata.yaml`` and one
``<folder>_0.mcap`` (profile ``ros2``, zstd chunks, ``ros2msg`` schemas with the full
concatenated definition, ``cdr`` channels carrying ``offered_qos_profiles`` and
``topic_type_hash`` metadata, and a ``rosbag2`` metadata record at close).

Crash safety: every finished chunk is handed to the OS at once, so after ``kill -9`` the file is
readable up to its last complete chunk; :func:`juggler_bringup.bag_repair.repair_bag` then
rewrites a complete MCAP and ``metadata.yaml``.

Example::

    with BagWriter('run1') as bag:
        bag.add_topic('/sim/ball_truth', 'juggler_msgs/msg/BallStateArray', [QosProfile()])
        bag.write('/sim/ball_truth', serialize_message(msg), log_time_ns=t)
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import TracebackType
from typing import BinaryIO, Iterable

import mcap
import yaml
from mcap.writer import CompressionType, Writer

from .bag_metadata import (
    BagInfo,
    QosProfile,
    TopicInfo,
    dump_qos_profiles,
    write_metadata,
)
from .msg_definitions import full_message_definition, type_description_hash

__all__ = ['DEFAULT_CHUNK_SIZE', 'LIBRARY', 'BagWriter', 'BagWriterError', 'mcap_file_name']

DEFAULT_CHUNK_SIZE = 2 * 1024 * 1024
LIBRARY = f'juggler_bringup.bag_writer (mcap-python {mcap.__version__})'


class BagWriterError(RuntimeError):
    """The bag cannot be written as asked."""


def mcap_file_name(bag_dir: Path) -> str:
    """The storage file name rosbag2 uses for the first file of ``bag_dir``."""
    return f'{Path(bag_dir).name}_0.mcap'


class _ChunkFlushingFile:
    """A file whose every write goes straight to the OS (the MCAP writer writes whole records).

    Deliberately not an ``io.RawIOBase``: the MCAP writer would wrap that in a buffer again.
    """

    def __init__(self, path: Path) -> None:
        self._file: BinaryIO = open(path, 'wb')  # noqa: SIM115 - closed in close()

    def write(self, data: bytes) -> int:  # type: ignore[override]
        written = self._file.write(data)
        self._file.flush()
        return written

    def tell(self) -> int:
        return self._file.tell()

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


class BagWriter:
    """Writes one rosbag2 MCAP bag; use as a context manager or call open()/close()."""

    def __init__(
        self,
        bag_dir: str | Path,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        custom_data: dict[str, str] | None = None,
        overwrite: bool = False,
        file_name: str | None = None,
    ) -> None:
        self.bag_dir = Path(bag_dir)
        self.chunk_size = chunk_size
        self.overwrite = overwrite
        self._info = BagInfo(relative_file_path=file_name or mcap_file_name(self.bag_dir))
        self._stream: _ChunkFlushingFile | None = None
        self._writer: Writer | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, TopicInfo] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        for key, value in (custom_data or {}).items():
            self.set_custom_data(key, value)

    # -- life cycle ------------------------------------------------------------------------
    @property
    def path(self) -> Path:
        """The MCAP storage file."""
        return self.bag_dir / self._info.relative_file_path

    def open(self) -> BagWriter:
        if self._writer is not None:
            raise BagWriterError(f'bag {self.bag_dir} is already open')
        if self.bag_dir.exists():
            if any(self.bag_dir.iterdir()) and not self.overwrite:
                raise BagWriterError(
                    f'bag folder {self.bag_dir} exists and is not empty; expected a new path '
                    '(or pass overwrite=True)')
            for stale in self.bag_dir.glob('*.mcap'):
                stale.unlink()
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self._stream = _ChunkFlushingFile(self.path)
        self._writer = Writer(self._stream, chunk_size=self.chunk_size,
                              compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._write_metadata()
        return self

    def close(self) -> None:
        """Finish the MCAP (summary, indexes) and write the final ``metadata.yaml``."""
        if self._writer is None:
            return
        writer, self._writer = self._writer, None
        info = self.info
        inner = yaml.safe_dump(info.to_metadata(), sort_keys=False)
        writer.add_metadata('rosbag2', {'serialized_metadata': inner})
        writer.finish()
        assert self._stream is not None
        self._stream.close()
        self._stream = None
        write_metadata(self.bag_dir, info)

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- content ---------------------------------------------------------------------------
    @property
    def info(self) -> BagInfo:
        """The bag's metadata as it stands now (counts, times, topics)."""
        start = self._start_ns or 0
        return replace(self._info, topics=[replace(t) for t in self._topics.values()],
                       starting_time_ns=start,
                       duration_ns=max(0, self._end_ns - start))

    @property
    def topics(self) -> dict[str, TopicInfo]:
        return dict(self._topics)

    def set_custom_data(self, key: str, value: str) -> None:
        """Store a string pair in ``custom_data`` (e.g. the scenario's apex set point)."""
        if not isinstance(key, str) or not isinstance(value, str):
            raise TypeError(f'custom_data takes str keys and values, got {key!r}: {value!r}')
        self._info.custom_data[key] = value
        if self._writer is not None:
            self._write_metadata()

    def add_topic(self, name: str, type_name: str,
                  offered_qos_profiles: Iterable[QosProfile] = (),
                  message_definition: str | None = None) -> None:
        """Declare a topic (once); ``message_definition`` defaults to the installed .msg text."""
        writer = self._require_open()
        if name in self._topics:
            if self._topics[name].type != type_name:
                raise BagWriterError(
                    f'topic {name} was added with type {self._topics[name].type}, '
                    f'now {type_name}; one topic has one type in a bag')
            return
        if type_name not in self._schemas:
            text = message_definition if message_definition is not None else \
                full_message_definition(type_name)
            self._schemas[type_name] = writer.register_schema(
                name=type_name, encoding='ros2msg', data=text.encode('utf-8'))
        profiles = list(offered_qos_profiles)
        type_hash = type_description_hash(type_name)
        self._channels[name] = writer.register_channel(
            topic=name, message_encoding='cdr', schema_id=self._schemas[type_name],
            metadata={'offered_qos_profiles': dump_qos_profiles(profiles),
                      'topic_type_hash': type_hash})
        self._topics[name] = TopicInfo(name=name, type=type_name,
                                       offered_qos_profiles=profiles,
                                       type_description_hash=type_hash)
        self._write_metadata()

    def write(self, topic: str, data: bytes | memoryview, log_time_ns: int,
              publish_time_ns: int | None = None, sequence: int = 0) -> None:
        """Append one serialized message received at ``log_time_ns``."""
        writer = self._require_open()
        channel = self._channels.get(topic)
        if channel is None:
            raise BagWriterError(f'topic {topic} was not added; call add_topic first '
                                 f'(known: {sorted(self._channels)})')
        writer.add_message(channel_id=channel, log_time=int(log_time_ns), data=bytes(data),
                           publish_time=int(log_time_ns if publish_time_ns is None
                                            else publish_time_ns),
                           sequence=sequence & 0xFFFFFFFF)
        stamp = int(log_time_ns)
        self._start_ns = stamp if self._start_ns is None else min(self._start_ns, stamp)
        self._end_ns = max(self._end_ns, stamp)
        self._topics[topic].message_count += 1

    def flush(self) -> None:
        """Close the current chunk now, so everything written so far survives a crash."""
        self._require_open().flush()

    # -- helpers ---------------------------------------------------------------------------
    def _require_open(self) -> Writer:
        if self._writer is None:
            raise BagWriterError(f'bag {self.bag_dir} is not open; use it in a with block')
        return self._writer

    def _write_metadata(self) -> None:
        # Provisional metadata.yaml: topics and custom_data survive a crash; counts do not.
        write_metadata(self.bag_dir, self.info)
