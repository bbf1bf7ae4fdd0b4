"""Reading rosbag2 MCAP bags without a ROS graph: messages are decoded from the schemas stored
in the file (mcap_ros2), so no message package needs to be installed.

An intact file is read through its index, in log-time order. A file without a readable summary
(the recorder was killed, or the file was cut) is read record by record up to the first damaged
or missing byte; what was read is sorted by log time and kept in memory. Such a file raises
:class:`BagTruncatedError` unless the caller passes ``allow_truncated=True``, in which case a
:class:`BagTruncatedWarning` says how many messages were recovered.
"""

from __future__ import annotations

import os
import struct
import warnings
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import zstandard
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Header, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from arms_cell.bag.errors import BagError, BagTruncatedError, BagTruncatedWarning
from arms_cell.bag.metadata import METADATA_FILE, STORAGE_IDENTIFIER, load_metadata

# What reading a damaged or cut MCAP file can raise (lz4 raises RuntimeError).
_DAMAGE = (McapError, ValueError, struct.error, RuntimeError, zstandard.ZstdError)

_Entry = tuple[Schema | None, Channel, Message]


class BagMessage(NamedTuple):
    """One decoded message of a bag."""

    topic: str
    msg_type: str
    log_time_ns: int
    message: Any


def bag_files(directory: str | os.PathLike[str]) -> list[Path]:
    """The .mcap files of a bag directory in recording order: those metadata.yaml lists, or
    (without metadata.yaml, e.g. after a crash) every .mcap file in it.

    Raises:
        BagError: the directory is missing, is not a bag, or lists missing or unsupported files.
    """
    bag = Path(directory)
    if not bag.is_dir():
        raise BagError(bag, "no such bag directory")
    if not (bag / METADATA_FILE).is_file():
        files = sorted(bag.glob("*.mcap"), key=_split_index)
        if not files:
            raise BagError(bag, f"not a bag: no {METADATA_FILE} and no .mcap file")
        return files
    information = load_metadata(bag)
    storage = information.get("storage_identifier")
    if storage != STORAGE_IDENTIFIER or information.get("compression_mode"):
        raise BagError(bag, f"storage '{storage}' with compression mode "
                       f"'{information.get('compression_mode')}' is not supported (MCAP only)")
    files = [bag / Path(name).name for name in information.get("relative_file_paths") or []]
    if not files:
        raise BagError(bag, f"{METADATA_FILE} lists no file")
    if missing := [f.name for f in files if not f.is_file()]:
        raise BagError(bag, f"{METADATA_FILE} lists files that are missing: {missing}")
    return files


def read_bag(
    directory: str | os.PathLike[str],
    topics: str | Iterable[str] | None = None,
    *,
    allow_truncated: bool = False,
    start_ns: int | None = None,
    end_ns: int | None = None,
) -> Iterator[BagMessage]:
    """The messages of a bag, decoded, file after file, each file in log-time order.

    Args:
        directory: the bag directory.
        topics: a topic or topics to read; ``None`` for all.
        allow_truncated: read truncated files as far as they go (with a warning) instead of
            raising.
        start_ns, end_ns: only the messages logged in [start_ns, end_ns) (ns, log time);
            ``None``: from the first, up to the last. An indexed file is only decoded there.

    Raises (at the call, before any message is yielded):
        BagError: not a bag, or a requested topic is not in it.
        BagTruncatedError: a file is truncated and ``allow_truncated`` is false.
    """
    bag = Path(directory)
    sources = _open_sources(bag, allow_truncated)
    wanted = None if topics is None else ({topics} if isinstance(topics, str) else set(topics))
    if wanted is not None:
        available = {channel.topic for source in sources for channel in source.channels.values()}
        if missing := sorted(wanted - available):
            raise BagError(bag, f"no topic {missing} in the bag; its topics: {sorted(available)}")
    return _decoded(sources, wanted, start_ns, end_ns)


def topic_counts(
    directory: str | os.PathLike[str], *, allow_truncated: bool = False
) -> dict[str, int]:
    """Messages per topic (topics without messages count 0), from the files' statistics, or
    by reading a file that has none. Raises as :func:`read_bag` does."""
    counts: Counter[str] = Counter()
    for source in _open_sources(Path(directory), allow_truncated):
        for channel_id, channel in source.channels.items():
            counts[channel.topic] += source.counts.get(channel_id, 0)
    return dict(counts)


class RawTopic(NamedTuple):
    """A topic as a file stores it: its channel and its schema."""

    channel: Channel
    schema: Schema | None


def raw_records(
    directory: str | os.PathLike[str], *, allow_truncated: bool = False
) -> tuple[list[RawTopic], Iterator[tuple[Channel, Message]]]:
    """Every topic of a bag (with no message too) and every message undecoded, file after file,
    each file in log-time order: what a copy of the bag needs. Raises as :func:`read_bag` does."""
    sources = _open_sources(Path(directory), allow_truncated)
    topics = [RawTopic(channel, source.schemas.get(channel.schema_id))
              for source in sources for channel in source.channels.values()]
    messages = ((channel, message) for source in sources for _, channel, message in source.messages(None, None, None))
    return topics, messages


@dataclass(frozen=True)
class _Source:
    """One .mcap file: its schemas, channels and message counts, and how to read its messages."""

    path: Path
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    counts: dict[int, int]
    messages: Callable[[set[str] | None, int | None, int | None], Iterator[_Entry]]  # topics, [start, end) ns


def _open_sources(bag: Path, allow_truncated: bool) -> list[_Source]:
    sources = []
    for path in bag_files(bag):
        source, truncation = _open_source(path)
        if truncation is not None:
            if not allow_truncated:
                raise truncation
            warnings.warn(str(truncation), BagTruncatedWarning, stacklevel=3)
        sources.append(source)
    return sources


def _open_source(path: Path) -> tuple[_Source, BagTruncatedError | None]:
    """The file read through its summary, or else record by record (with the truncation found)."""
    try:
        with path.open("rb") as stream:
            summary = SeekingReader(stream).get_summary()
    except _DAMAGE:
        summary = None
    if summary is None or summary.statistics is None:
        return _scan(path)

    def indexed(topics: set[str] | None, start: int | None, end: int | None) -> Iterator[_Entry]:
        with path.open("rb") as stream:
            yield from SeekingReader(stream).iter_messages(topics=topics, log_time_order=True, starting_at=start,
                                                           ending_before=end)

    counts = dict(summary.statistics.channel_message_counts)
    return _Source(path, summary.schemas, summary.channels, counts, indexed), None


def _scan(path: Path) -> tuple[_Source, BagTruncatedError | None]:
    """Read a file record by record up to its footer or its first unreadable byte."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    entries: list[_Entry] = []
    header_seen = False
    reason = None
    with path.open("rb") as stream:
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, Header):
                    header_seen = True
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is None:
                        raise McapError(f"message on unknown channel {record.channel_id}")
                    entries.append((schemas.get(channel.schema_id), channel, record))
        except EndOfFile:
            reason = f"it ends after {path.stat().st_size} bytes, before its footer"
        except _DAMAGE as error:
            reason = f"unreadable after byte {stream.tell()}: {error}"
    if not header_seen:
        raise BagError(path, f"not an MCAP file ({reason or 'no header record'})")
    entries.sort(key=lambda entry: entry[2].log_time)
    counts = Counter(channel.id for _, channel, _ in entries)

    def recovered(topics: set[str] | None, start: int | None, end: int | None) -> Iterator[_Entry]:
        return (e for e in entries if (topics is None or e[1].topic in topics)
                and (start is None or e[2].log_time >= start) and (end is None or e[2].log_time < end))

    truncation = None if reason is None else BagTruncatedError(path, len(entries), reason)
    return _Source(path, schemas, channels, dict(counts), recovered), truncation


def _decoded(sources: list[_Source], topics: set[str] | None, start: int | None,
             end: int | None) -> Iterator[BagMessage]:
    for source in sources:
        factory = DecoderFactory()  # one per file: it caches decoders by schema id
        for schema, channel, message in source.messages(topics, start, end):
            try:
                decoder = factory.decoder_for(channel.message_encoding, schema)
            except McapError as error:
                raise BagError(source.path, f"topic '{channel.topic}': {error}") from error
            if decoder is None or schema is None:
                raise BagError(source.path, f"topic '{channel.topic}': cannot decode "
                               f"'{channel.message_encoding}' messages with schema "
                               f"{schema.encoding if schema else None!r} (need cdr, ros2msg)")
            yield BagMessage(channel.topic, schema.name, message.log_time, decoder(message.data))


def _split_index(path: Path) -> tuple[str, int]:
    """Sort key of rosbag2 split files: ``name_10.mcap`` after ``name_9.mcap``."""
    stem, _, index = path.stem.rpartition("_")
    return (stem, int(index)) if index.isdigit() else (path.stem, -1)
