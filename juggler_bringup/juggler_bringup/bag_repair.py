"""Recover a bag whose recorder died (``kill -9``, power loss): ``ros2 bag reindex`` for us.

Core module (no rclpy). :class:`~juggler_bringup.bag_writer.BagWriter` hands every finished
chunk to the OS at once, so a killed recording is a valid MCAP up to its last complete chunk,
without summary or footer. :func:`repair_bag` scans the records that survive, rewrites them
into a complete MCAP (summary, indexes, statistics) in place of the broken one, and writes
``metadata.yaml`` from what it found, keeping the ``custom_data`` of the provisional one.
A bag that is already complete only gets its ``metadata.yaml`` rebuilt.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from .bag_metadata import BagInfo, load_metadata, parse_qos_profiles, write_metadata
from .bag_reader import BagReader, BagReaderError, find_storage_file
from .bag_writer import BagWriter

__all__ = ['RepairReport', 'repair_bag']


@dataclass
class RepairReport:
    """What :func:`repair_bag` found and did."""

    bag_dir: Path
    storage_file: Path
    rewritten: bool
    message_counts: dict[str, int] = field(default_factory=dict)
    stopped_because: str = ''

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())

    def summary(self) -> str:
        """What a person reads after ``juggler repair``: what was done and what is in the bag."""
        action = ('rewrote ' + str(self.storage_file) + ' from the records that survived'
                  if self.rewritten else
                  f'{self.storage_file} was complete; rebuilt {self.bag_dir}/metadata.yaml')
        lines = [f'{self.bag_dir}: {action}',
                 f'{self.message_count} messages on {len(self.message_counts)} topics:']
        width = max((len(t) for t in self.message_counts), default=0)
        lines += [f'  {topic:<{width}}  {count:>8}'
                  for topic, count in sorted(self.message_counts.items())]
        if self.stopped_because:
            lines.append(f'the scan stopped at the torn end of the file ({self.stopped_because})')
        return '\n'.join(lines)


def _old_custom_data(bag_dir: Path) -> dict[str, str]:
    try:
        return load_metadata(bag_dir).custom_data
    except (FileNotFoundError, ValueError, KeyError, TypeError):
        return {}


def _rewrite_metadata_from_summary(bag_dir: Path, storage: Path,
                                   custom_data: dict[str, str]) -> RepairReport | None:
    try:
        with BagReader(storage) as reader:
            info = BagInfo(relative_file_path=storage.name, topics=list(reader.topics.values()),
                           starting_time_ns=reader.start_time_ns,
                           duration_ns=reader.end_time_ns - reader.start_time_ns,
                           custom_data=custom_data)
    except (BagReaderError, McapError, EOFError, ValueError):
        return None
    write_metadata(bag_dir, info)
    return RepairReport(bag_dir, storage, rewritten=False,
                        message_counts={t.name: t.message_count for t in info.topics})


def _salvage(storage: Path, out: BagWriter) -> str:
    """Copy every complete record of ``storage`` into ``out``; return why the scan stopped."""
    schemas: dict[int, Schema] = {}
    topics: dict[int, str] = {}
    with open(storage, 'rb') as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel) and record.id not in topics:
                    schema = schemas.get(record.schema_id)
                    if schema is None:
                        continue
                    out.add_topic(record.topic, schema.name,
                                  parse_qos_profiles(record.metadata.get('offered_qos_profiles')),
                                  message_definition=schema.data.decode('utf-8'))
                    topics[record.id] = record.topic
                elif isinstance(record, Message) and record.channel_id in topics:
                    out.write(topics[record.channel_id], record.data, record.log_time,
                              record.publish_time, record.sequence)
        except Exception as exc:  # noqa: BLE001 - a torn tail raises whatever the parser hits
            return f'{type(exc).__name__}: {exc}'
    return ''


def repair_bag(bag_dir: str | Path, *, keep_original: bool = False) -> RepairReport:
    """Make ``bag_dir`` a complete bag again; returns what was recovered.

    ``keep_original`` keeps the torn file as ``<name>.mcap.broken``.
    """
    bag_dir = Path(bag_dir)
    storage = find_storage_file(bag_dir)
    custom_data = _old_custom_data(bag_dir)
    report = _rewrite_metadata_from_summary(bag_dir, storage, custom_data)
    if report is not None:
        return report
    tmp_dir = bag_dir / '.repair'
    writer = BagWriter(tmp_dir, custom_data=custom_data, overwrite=True, file_name=storage.name)
    with writer:
        stopped = _salvage(storage, writer)
    if keep_original:
        storage.replace(storage.with_name(storage.name + '.broken'))
    (tmp_dir / storage.name).replace(storage)
    info = writer.info
    write_metadata(bag_dir, info)
    shutil.rmtree(tmp_dir)
    return RepairReport(bag_dir, storage, rewritten=True,
                        message_counts={t.name: t.message_count for t in info.topics},
                        stopped_because=stopped)
