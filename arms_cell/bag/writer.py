"""Writing rosbag2 bags: a directory with ``<name>_0.mcap`` and ``metadata.yaml``.

The MCAP file has the layout rosbag2's MCAP storage plugin writes (profile ``ros2``, schemas
``ros2msg`` named ``pkg/msg/Type``, messages ``cdr``, channel metadata ``offered_qos_profiles``
and ``topic_type_hash``), is chunked and compressed, and ends with a full summary (chunk
indexes, statistics) so that readers can seek in it.

Crash safety: every finished chunk is handed to the operating system at once, and the chunk in
progress is finished at least every ``flush_period_s``; if the process is killed, the file up to
its last finished chunk stays readable by a streaming reader (``read_bag(...,
allow_truncated=True)`` recovers it). ``metadata.yaml`` is written when the bag is opened and
each time a topic is added, so a killed recording still names its topics; its message counts are
only final after :meth:`BagWriter.close`.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from arms_cell import __version__
from arms_cell.bag.errors import BagError
from arms_cell.bag.metadata import (
    METADATA_FILE,
    SERIALIZATION_FORMAT,
    TopicRecord,
    bag_information,
    dump_yaml,
    qos_profiles_yaml,
    write_metadata,
)
from arms_cell.bag.schema import (
    SCHEMA_ENCODING,
    full_type_name,
    message_definition,
    type_description_hash,
)
from arms_cell.errors import ConfigError

PROFILE = "ros2"
LIBRARY = f"arms_cell {__version__}; {LIBRARY_IDENTIFIER}"
_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}

QosProfile = Mapping[str, Any]


class BagWriter:
    """Writes one rosbag2 bag (MCAP storage, metadata version 9). Thread-safe.

    Args:
        directory: the bag directory; created if missing, refused if it already holds a bag.
        compression: chunk compression, ``"zstd"``, ``"lz4"`` or ``"none"``.
        chunk_size: uncompressed bytes after which a chunk is finished and written.
        flush_period_s: the longest time a written message may wait in an unfinished chunk
            (seconds of wall-clock time); ``None`` to finish chunks by size only.
        custom_data: string pairs stored as the bag's ``custom_data``.
        prefixes: install prefixes searched for .msg files (default: see
            :func:`arms_cell.bag.schema.interface_prefixes`).
    """

    def __init__(
        self,
        directory: str | os.PathLike[str],
        *,
        compression: str = "zstd",
        chunk_size: int = 1 << 20,
        flush_period_s: float | None = 1.0,
        custom_data: Mapping[str, str] | None = None,
        prefixes: Sequence[Path] | None = None,
    ) -> None:
        if compression not in _COMPRESSION:
            raise ConfigError("compression", compression, f"one of {sorted(_COMPRESSION)}")
        if chunk_size <= 0:
            raise ConfigError("chunk_size", chunk_size, "a positive number of bytes")
        if flush_period_s is not None and flush_period_s <= 0:
            raise ConfigError("flush_period_s", flush_period_s, "None or > 0 s")
        self.directory = Path(directory).absolute()
        if (self.directory / METADATA_FILE).exists() or any(self.directory.glob("*.mcap")):
            raise BagError(self.directory, "already holds a bag; record into a new directory")
        self.directory.mkdir(parents=True, exist_ok=True)
        self.path = self.directory / f"{self.directory.name}_0.mcap"
        self._custom_data = dict(custom_data or {})
        self._prefixes = prefixes
        self._flush_period_s = flush_period_s
        self._lock = threading.Lock()
        self._topics: dict[str, TopicRecord] = {}
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._closed = False
        self._file = self.path.open("wb")
        self._mcap = Writer(self._file, chunk_size=chunk_size,
                            compression=_COMPRESSION[compression])
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._last_flush = time.monotonic()
        self._write_metadata_file()

    def add_topic(
        self,
        name: str,
        msg_type: str,
        qos: QosProfile | Sequence[QosProfile] | None = None,
        *,
        definition: str | None = None,
        type_hash: str | None = None,
    ) -> None:
        """Declare a topic before writing to it.

        Args:
            name: the fully qualified topic name (``/arm/joint_states``).
            msg_type: ``pkg/msg/Type`` (``pkg/Type`` is accepted and stored in full).
            qos: the publisher's offered QoS profile, or one per publisher; keys and values as
                in :func:`arms_cell.bag.metadata.qos_profiles_yaml`; ``None`` for rclpy's default.
            definition, type_hash: the type's ``ros2msg`` schema text and its RIHS01 hash, as
                another bag stores them (a copy keeps them); ``None``: from the installed .msg files.

        Adding a topic again with the same type does nothing.

        Raises:
            BagError: the name is not a topic name, or the topic exists with another type.
            MessageDefinitionNotFoundError: no .msg file for the type or a dependency.
            ConfigError: a QoS value is not allowed.
        """
        if not name.startswith("/") or name.endswith("/"):
            raise BagError(self.directory, f"'{name}' is not a fully qualified topic name")
        try:
            msg_type = full_type_name(msg_type)
        except ValueError as error:
            raise BagError(self.directory, f"topic '{name}': {error}") from error
        profiles = [qos or {}] if qos is None or isinstance(qos, Mapping) else list(qos)
        with self._lock:
            self._check_open()
            if (known := self._topics.get(name)) is not None:
                if known.msg_type != msg_type:
                    raise BagError(self.directory, f"topic '{name}' already has type "
                                   f"'{known.msg_type}', not '{msg_type}'")
                return
            topic = TopicRecord(
                name=name,
                msg_type=msg_type,
                offered_qos_profiles=qos_profiles_yaml(profiles),
                type_description_hash=type_hash or type_description_hash(msg_type, self._prefixes),
            )
            if msg_type not in self._schemas:
                text = definition if definition is not None else message_definition(msg_type, self._prefixes)
                self._schemas[msg_type] = self._mcap.register_schema(
                    msg_type, SCHEMA_ENCODING, text.encode("utf-8"))
            self._channels[name] = self._mcap.register_channel(
                name,
                SERIALIZATION_FORMAT,
                self._schemas[msg_type],
                {
                    "offered_qos_profiles": topic.offered_qos_profiles,
                    "topic_type_hash": topic.type_description_hash,
                },
            )
            self._topics[name] = topic
            self._write_metadata_file()

    def write(
        self,
        topic: str,
        data: bytes | bytearray | memoryview,
        log_time_ns: int,
        publish_time_ns: int | None = None,
    ) -> None:
        """Append one serialized (CDR) message.

        Args:
            topic: a topic declared with :meth:`add_topic`.
            data: the message's CDR bytes, as a ``raw=True`` subscription gives them (what
                rosbag2 stores). ``rclpy.serialization.serialize_message`` also works, but with
                Fast DDS its bytes end with slack up to the estimated size, which mcap_ros2 and
                this package's reader ignore and rosbags rejects ("CDR message size mismatch").
            log_time_ns: reception time, nanoseconds (the bag's time axis).
            publish_time_ns: publication time, nanoseconds; defaults to ``log_time_ns``.

        Raises:
            BagError: the bag is closed, the topic unknown, or a time negative.
        """
        publish_time_ns = log_time_ns if publish_time_ns is None else publish_time_ns
        if log_time_ns < 0 or publish_time_ns < 0:
            raise BagError(self.path, f"topic '{topic}': negative time "
                           f"(log {log_time_ns} ns, publish {publish_time_ns} ns)")
        with self._lock:
            self._check_open()
            record = self._topics.get(topic)
            if record is None:
                raise BagError(self.path, f"topic '{topic}' was not added; "
                               f"known topics: {sorted(self._topics)}")
            self._mcap.add_message(self._channels[topic], log_time=log_time_ns,
                                   data=bytes(data), publish_time=publish_time_ns)
            record.message_count += 1
            if self._start_ns is None or log_time_ns < self._start_ns:
                self._start_ns = log_time_ns
            self._end_ns = max(self._end_ns, log_time_ns)
            if self._flush_period_s is not None and \
                    time.monotonic() - self._last_flush >= self._flush_period_s:
                self._flush_locked()
            else:
                self._file.flush()  # a chunk finished by size goes to the OS now

    def flush(self) -> None:
        """Finish the chunk in progress and hand everything written so far to the OS."""
        with self._lock:
            self._check_open()
            self._flush_locked()

    def close(self) -> None:
        """Write the summary and the final metadata.yaml. Calling it again does nothing."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            information = self._information()
            # rosbag2 also keeps its metadata inside the file (read by newer rosbag2 versions).
            self._mcap.add_metadata("rosbag2", {"serialized_metadata": dump_yaml(information)})
            self._mcap.finish()
            self._file.close()
            write_metadata(self.directory, information)

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(self.path, "bag is closed")

    def _flush_locked(self) -> None:
        self._mcap.flush()
        self._last_flush = time.monotonic()

    def _information(self) -> dict[str, Any]:
        start = self._start_ns if self._start_ns is not None else 0
        return bag_information(self.path.name, list(self._topics.values()), start,
                               max(start, self._end_ns), self._custom_data)

    def _write_metadata_file(self) -> None:
        write_metadata(self.directory, self._information())
