# Copyright 2026 Inverse dynamics learner maintainers
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are met:
#
#    * Redistributions of source code must retain the above copyright
#      notice, this list of conditions and the following disclaimer.
#
#    * Redistributions in binary form must reproduce the above copyright
#      notice, this list of conditions and the following disclaimer in the
#      documentation and/or other materials provided with the distribution.
#
#    * Neither the name of the Inverse dynamics learner maintainers nor the names of its
#      contributors may be used to endorse or promote products derived from
#      this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
# AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
# IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE
# ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE
# LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
# CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
# SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
# INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN
# CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE)
# ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
# POSSIBILITY OF SUCH DAMAGE.


"""
Record ROS 2 topics to MCAP the way rosbag2's MCAP storage plugin (Jazzy) does, and read them.

:class:`McapRecorder` writes one ``.mcap`` file with the ``ros2`` profile: one ``ros2msg``
schema per message type (named like ``sensor_msgs/msg/JointState``, the concatenated
definition with dependencies), one ``cdr`` channel per topic whose metadata holds
``offered_qos_profiles`` (the YAML rosbag2 writes) and ``topic_type_hash`` (RIHS01), chunked
and compressed with zstd, with message indexes, chunk indexes, a Statistics record, summary
offsets and the ``rosbag2`` metadata record (``serialized_metadata``) that ``ros2 bag info``
and ``ros2 bag play`` read from a single MCAP file.

Every finished chunk is handed to the operating system at once (the file is written without a
user-space buffer), so a hard crash loses at most the chunk being filled; ``close()`` (also
from ``finally``/``KeyboardInterrupt`` or the context manager) writes the summary.

:func:`read_messages` reads any ROS 2 MCAP (ours, or one from ``ros2 bag record``, as a file or
a bag directory) and decodes the messages with ``rosbags`` from the schemas embedded in the
file; a file whose end is missing (crash) is read up to its last complete chunk.

Example::

    with McapRecorder("run.mcap", CONVENTION_TOPICS) as rec:
        rec.write("/clock", clock(t_ns), t_ns)
    for topic, typename, t_ns, msg in read_messages("run.mcap", ["/clock"]):
        ...
"""

from __future__ import annotations

import array
from collections.abc import Iterable, Iterator, Mapping
import contextlib
import dataclasses
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
import io
import logging
import os
from pathlib import Path
import re
import struct
import sys
from typing import Any, NamedTuple
import zlib

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC
import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import get_types_from_idl, get_types_from_msg, get_typestore, Stores

from .ros_messages import (
    cdr_serializer,
    cdr_writers,
    CLOCK,
    DIAGNOSTIC_ARRAY,
    FLOAT64_MULTIARRAY,
    JOINT_STATE,
    JOINT_TRAJECTORY,
    msgdef,
    type_hash,
    TYPESTORE,
)

__all__ = [
    'CONVENTION_TOPICS',
    'DEFAULT_CHUNK_SIZE',
    'QOS_PROFILES',
    'ZSTD_LEVEL',
    'BagSummary',
    'McapRecorder',
    'QosProfile',
    'ReadStats',
    'RecordedMessage',
    'TopicSummary',
    'qos_yaml',
    'read_messages',
    'summarize',
]

_log = logging.getLogger(__name__)

#: mcap-cpp's default chunk size (768 KiB), which rosbag2's MCAP plugin uses; ≈2 s of our
#: topics at 1 kHz uncompressed, so a crash loses at most about that much.
DEFAULT_CHUNK_SIZE = 768 * 1024

_INFINITE = (9223372036, 854775807)  # RMW_DURATION_INFINITE as rosbag2 records it
_TOPIC_RE = re.compile(r'^/[A-Za-z_~{][A-Za-z0-9_/{}~]*$')


def _pkg_version(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return 'unknown'


#: Header ``library`` string: who wrote the file (we do not impersonate libmcap).
LIBRARY = (f"inverse_dynamics_learner {_pkg_version('inverse_dynamics_learner')}; "
           f"mcap-python {_pkg_version('mcap')}; rosbags {_pkg_version('rosbags')}")


@dataclass(frozen=True)
class QosProfile:
    """
    An offered QoS profile as rosbag2 (metadata version 9) records it.

    ``history``: keep_last | keep_all | system_default | unknown; ``depth`` ≥ 0;
    ``reliability``: reliable | best_effort | system_default; ``durability``: volatile |
    transient_local | system_default; deadline, lifespan and liveliness lease are infinite.
    """

    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    liveliness: str = 'automatic'

    def __post_init__(self) -> None:
        """Check every policy against the names rmw uses."""
        choices = {
            'history': ('keep_last', 'keep_all', 'system_default', 'unknown'),
            'reliability': ('reliable', 'best_effort', 'system_default', 'unknown'),
            'durability': ('volatile', 'transient_local', 'system_default', 'unknown'),
            'liveliness': ('automatic', 'manual_by_topic', 'system_default', 'unknown'),
        }
        for field, allowed in choices.items():
            if getattr(self, field) not in allowed:
                raise ValueError(f'QosProfile.{field} must be one of {allowed}, '
                                 f'got {getattr(self, field)!r}')
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or self.depth < 0:
            raise ValueError(f'QosProfile.depth must be an int >= 0, got {self.depth!r}')

    def to_yaml_lines(self) -> list[str]:
        """Return the YAML mapping lines (no indent) in rosbag2's key order."""
        sec, nsec = _INFINITE
        lines = [f'history: {self.history}', f'depth: {self.depth}',
                 f'reliability: {self.reliability}', f'durability: {self.durability}']
        for key in ('deadline', 'lifespan'):
            lines += [f'{key}:', f'  sec: {sec}', f'  nsec: {nsec}']
        lines += [f'liveliness: {self.liveliness}', 'liveliness_lease_duration:',
                  f'  sec: {sec}', f'  nsec: {nsec}', 'avoid_ros_namespace_conventions: false']
        return lines

    def to_dict(self) -> dict[str, Any]:
        """Return the profile as the nested dict rosbag2 writes into metadata (version 9)."""
        inf = {'sec': _INFINITE[0], 'nsec': _INFINITE[1]}
        return {'history': self.history, 'depth': self.depth,
                'reliability': self.reliability, 'durability': self.durability,
                'deadline': dict(inf), 'lifespan': dict(inf), 'liveliness': self.liveliness,
                'liveliness_lease_duration': dict(inf),
                'avoid_ros_namespace_conventions': False}


#: Named QoS profiles: rclcpp's SensorDataQoS (best effort, depth 5) and the default
#: reliable profile (depth 10), as the conventions ask.
QOS_PROFILES: dict[str, QosProfile] = {
    'sensor_data': QosProfile(history='keep_last', depth=5, reliability='best_effort'),
    'reliable': QosProfile(history='keep_last', depth=10, reliability='reliable'),
    'default': QosProfile(history='keep_last', depth=10, reliability='reliable'),
}

#: The topics of ``shared/CONVENTIONS.md``: name -> (type, QoS profile name).
CONVENTION_TOPICS: dict[str, tuple[str, str]] = {
    '/joint_states': (JOINT_STATE, 'sensor_data'),
    '/clock': (CLOCK, 'sensor_data'),
    '/reference': (JOINT_TRAJECTORY, 'reliable'),
    '/feedforward': (JOINT_TRAJECTORY, 'reliable'),
    '/effort_controller/commands': (FLOAT64_MULTIARRAY, 'reliable'),
    '/learner/diagnostics': (DIAGNOSTIC_ARRAY, 'reliable'),
}


def qos_yaml(profiles: Iterable[QosProfile]) -> str:
    """Serialise offered QoS profiles like rosbag2's ``serialize_rclcpp_qos_vector`` (yaml-cpp)."""
    lines: list[str] = []
    for profile in profiles:
        body = profile.to_yaml_lines()
        lines.append('- ' + body[0])
        lines += ['  ' + line for line in body[1:]]
    return '\n'.join(lines)


def _yaml_scalar(value: Any) -> str:
    if value is None:
        return '~'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    text = str(value)
    if text == '' or not re.fullmatch(r'[A-Za-z0-9_./:+-]+', text) or text.lower() in (
            'true', 'false', 'yes', 'no', 'on', 'off', 'null', '~') or re.fullmatch(
            r'[-+]?[0-9.]+([eE][-+]?[0-9]+)?', text):
        return '"' + ''.join(_YAML_ESCAPES.get(c, c) for c in text) + '"'
    return text


# Escapes for YAML double-quoted scalars: a line break in a value (e.g. the run's config in
# custom_data) must survive as a line break, not be folded into a space by YAML readers.
_YAML_ESCAPES = {'\\': '\\\\', '"': '\\"', '\n': '\\n', '\r': '\\r', '\t': '\\t',
                 '\x00': '\\0'}


def _yaml_lines(node: Any, indent: int = 0) -> list[str]:
    """Emit block YAML in yaml-cpp's style (sequences indented under their key)."""
    pad = ' ' * indent
    lines: list[str] = []
    if isinstance(node, Mapping):
        for key, value in node.items():
            if isinstance(value, Mapping) and value:
                lines.append(f'{pad}{key}:')
                lines += _yaml_lines(value, indent + 2)
            elif isinstance(value, list) and value:
                lines.append(f'{pad}{key}:')
                lines += _yaml_lines(value, indent + 2)
            elif isinstance(value, (Mapping, list)):
                lines.append(f"{pad}{key}: {'{}' if isinstance(value, Mapping) else '[]'}")
            else:
                lines.append(f'{pad}{key}: {_yaml_scalar(value)}')
    else:
        for item in node:
            if isinstance(item, (Mapping, list)) and item:
                sub = _yaml_lines(item, indent + 2)
                lines.append(f'{pad}- {sub[0].lstrip()}')
                lines += sub[1:]
            else:
                lines.append(f'{pad}- {_yaml_scalar(item)}')
    return lines


class _DirectSink:
    """Binary file written without a user-space buffer, so finished chunks reach the OS."""

    def __init__(self, path: Path) -> None:
        self._file = open(path, 'wb', buffering=0)  # noqa: SIM115 - closed by McapRecorder
        self._pos = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        total = len(view)
        while view:
            written = self._file.write(view)
            if written is None:  # pragma: no cover - only for non-blocking files
                continue
            view = view[written:]
        self._pos += total
        return total

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        return None

    def fsync(self) -> None:
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


class _ChannelState:
    __slots__ = ('count', 'fallback', 'fast', 'general', 'id', 'last_ns', 'serialize',
                 'typename')

    def __init__(self, channel_id: int, typename: str) -> None:
        self.id = channel_id
        self.typename = typename
        self.serialize = cdr_serializer(typename)  # `serialize_cdr` bound to the type
        # (the two writers behind it, which `write_many` calls directly)
        self.fast, self.general, self.fallback = cdr_writers(typename)
        self.last_ns = -1
        self.count = 0


#: zstd level of the chunks: libmcap's ``CompressionLevel::Default`` for zstd in the version
#: rosbag2 Jazzy vendors (mcap C++ v1.3.0, ``mcap_vendor``), i.e. what ``ros2 bag record -s
#: mcap`` writes when its storage config asks for ``compression: Zstd`` (rosbag2's own default
#: is no compression; its ``zstd_fast`` preset uses level -5).  zstd's own default level 3
#: costs about twice the CPU time for 6 % smaller files of our topics.
ZSTD_LEVEL = 1


def _compressor(name: str) -> Any:
    if name == 'zstd':
        import zstandard

        return zstandard.ZstdCompressor(level=ZSTD_LEVEL).compress
    if name == 'lz4':
        import lz4.frame

        return lz4.frame.compress
    return None


_MESSAGE_HEAD = struct.Struct('<BQHIQQ')  # opcode, record length, channel, seq, log, publish
_OP_MESSAGE = int(Opcode.MESSAGE)  # (a plain int: an enum member is looked up per use)


def _record(record: Any) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


_INDEX_HEAD = struct.Struct('<BQHI')  # opcode, record length, channel id, entries length
_BIG_ENDIAN = sys.byteorder == 'big'


def _message_index_record(channel_id: int, flat: list[int]) -> bytes:
    """
    Return the MessageIndex record of one channel from flat [log_time ns, offset bytes, ...].

    The bytes of ``mcap.records.MessageIndex(channel_id, pairs).write`` (test_recording.py
    compares them) in one ``struct.pack`` and one array conversion instead of two 8-byte
    writes per message (``array.array``: 1.6x faster than ``np.array`` for these lists).
    """
    values = array.array('Q', flat)  # (native order: made little endian below)
    if _BIG_ENDIAN:  # pragma: no cover - little-endian machines only here
        values.byteswap()
    body = values.tobytes()
    return _INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + len(body), channel_id, len(body)) + body


class _ChunkedWriter:
    """
    Minimal chunked MCAP writer (records from ``mcap.records``; messages packed directly).

    Layout as the ``mcap`` writers make it: magic, Header, Schema and Channel records (outside
    chunks, so a file cut anywhere after them still names its topics), Chunks each followed
    by its MessageIndex records, Metadata, DataEnd, then the summary (Schemas, Channels,
    Statistics, ChunkIndexes, MetadataIndexes), SummaryOffsets, Footer with summary CRC, magic.
    A Message record costs one ``struct.pack`` instead of ``mcap.writer``'s seven writes.
    """

    def __init__(self, sink: _DirectSink, chunk_size: int, compression: str) -> None:
        self._sink = sink
        self._chunk_size = chunk_size
        self._compression = '' if compression == 'none' else compression
        self._compress = _compressor(compression)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk = bytearray()
        self._chunk_index: dict[int, list[int]] = {}  # channel -> [log_time, offset, ...]
        self._chunk_start_ns = 0
        self._chunk_end_ns = 0
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._message_count = 0
        self._start_ns = 0
        self._end_ns = 0

    def start(self, profile: str, library: str) -> None:
        self._sink.write(MCAP0_MAGIC + _record(Header(profile=profile, library=library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._sink.write(_record(schema))
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str]) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic, schema_id=schema_id,
                          message_encoding=message_encoding, metadata=metadata)
        self._channels.append(channel)
        self._counts[channel.id] = 0
        self._sink.write(_record(channel))
        return channel.id

    def add_message(self, channel_id: int, log_time: int, data: Any, publish_time: int,
                    sequence: int) -> None:
        chunk = self._chunk
        if chunk:
            if log_time < self._chunk_start_ns:
                self._chunk_start_ns = log_time
            if log_time > self._chunk_end_ns:
                self._chunk_end_ns = log_time
        else:
            self._chunk_start_ns = self._chunk_end_ns = log_time
        index = self._chunk_index.get(channel_id)
        if index is None:
            index = self._chunk_index[channel_id] = []
        index += (log_time, len(chunk))  # flat (log time, offset) pairs
        chunk += _MESSAGE_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence,
                                    log_time, publish_time)
        chunk += data
        if self._message_count == 0 or log_time < self._start_ns:
            self._start_ns = log_time
        if log_time > self._end_ns:
            self._end_ns = log_time
        self._message_count += 1
        self._counts[channel_id] += 1
        if len(chunk) >= self._chunk_size:
            self.flush()

    def flush(self) -> None:
        """Write the open chunk and its message indexes in one OS write."""
        if not self._chunk:
            return
        raw = bytes(self._chunk)
        data = self._compress(raw) if self._compress else raw
        chunk_bytes = _record(Chunk(compression=self._compression, data=data,
                                    message_start_time=self._chunk_start_ns,
                                    message_end_time=self._chunk_end_ns,
                                    uncompressed_crc=zlib.crc32(raw),
                                    uncompressed_size=len(raw)))
        start = self._sink.tell()
        offsets: dict[int, int] = {}
        parts = [chunk_bytes]
        pos = start + len(chunk_bytes)
        for cid, flat in self._chunk_index.items():
            part = _message_index_record(cid, flat)
            offsets[cid] = pos
            pos += len(part)
            parts.append(part)
        self._sink.write(b''.join(parts))
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start_ns, message_end_time=self._chunk_end_ns,
            chunk_start_offset=start, chunk_length=len(chunk_bytes),
            message_index_offsets=offsets, message_index_length=pos - start - len(chunk_bytes),
            compression=self._compression, compressed_size=len(data),
            uncompressed_size=len(raw)))
        self._chunk = bytearray()
        self._chunk_index = {}

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.flush()
        offset = self._sink.tell()
        record = _record(Metadata(name=name, metadata=data))
        self._sink.write(record)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(record),
                                                    name=name))

    def finish(self) -> None:
        """Write DataEnd, the summary section with offsets, the footer and the closing magic."""
        self.flush()
        self._sink.write(_record(DataEnd(data_section_crc=0)))
        summary_start = self._sink.tell()
        groups: list[tuple[int, list[Any]]] = [
            (Opcode.SCHEMA, list(self._schemas)),
            (Opcode.CHANNEL, list(self._channels)),
            (Opcode.STATISTICS, [Statistics(
                message_count=self._message_count, schema_count=len(self._schemas),
                channel_count=len(self._channels), attachment_count=0,
                metadata_count=len(self._metadata_indexes),
                chunk_count=len(self._chunk_indexes),
                message_start_time=self._start_ns, message_end_time=self._end_ns,
                channel_message_counts=dict(self._counts))]),
            (Opcode.CHUNK_INDEX, list(self._chunk_indexes)),
            (Opcode.METADATA_INDEX, list(self._metadata_indexes)),
        ]
        summary = bytearray()
        offsets = []
        for opcode, records in groups:
            if not records:
                continue
            group_start = summary_start + len(summary)
            for record in records:
                summary += _record(record)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=group_start,
                                         group_length=summary_start + len(summary)
                                         - group_start))
        summary_offset_start = summary_start + len(summary)
        for offset in offsets:
            summary += _record(offset)
        crc = zlib.crc32(bytes(summary))
        crc = zlib.crc32(struct.pack('<BQQQ', Opcode.FOOTER, 20, summary_start,
                                     summary_offset_start), crc)
        footer = _record(Footer(summary_start=summary_start,
                                summary_offset_start=summary_offset_start, summary_crc=crc))
        self._sink.write(bytes(summary) + footer + MCAP0_MAGIC)


_COMPRESSIONS = ('zstd', 'lz4', 'none')


_TIME_LIMIT = 2**63  # log and publish times are in [0, 2**63) ns


def _check_time(value: Any, argname: str) -> int:
    if type(value) is int:
        if 0 <= value < _TIME_LIMIT:
            return value
    elif not isinstance(value, bool) and hasattr(value, '__index__'):
        return _check_time(int(value), argname)
    raise ValueError(f'{argname} must be an int number of nanoseconds in [0, 2**63), '
                     f'got {value!r}')


class McapRecorder:
    """
    Write ROS 2 messages to one MCAP file as rosbag2's MCAP storage plugin (Jazzy) does.

    ``topics`` maps topic name -> (message type, QoS profile) where the type is a ROS 2 Jazzy
    type name (``sensor_msgs/msg/JointState``) and the QoS profile a name from
    :data:`QOS_PROFILES` or a :class:`QosProfile`. ``compression`` is ``"zstd"`` (default),
    ``"lz4"`` or ``"none"``; ``chunk_size`` in bytes (uncompressed). ``custom_data`` (str ->
    str) goes into the rosbag2 metadata. Log times are integer nanoseconds and must not
    decrease per topic. All arguments are checked before the file is created.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        topics: Mapping[str, tuple[str, str | QosProfile]],
        *,
        compression: str = 'zstd',
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        custom_data: Mapping[str, str] | None = None,
        ros_distro: str = 'jazzy',
    ) -> None:
        """Validate the arguments, create the file and write header, schemas and channels."""
        if compression not in _COMPRESSIONS:
            raise ValueError(f'compression must be one of {list(_COMPRESSIONS)}, '
                             f'got {compression!r}')
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise ValueError(f'chunk_size must be a positive int (bytes), got {chunk_size!r}')
        if not isinstance(topics, Mapping) or not topics:
            raise ValueError('topics must be a non-empty mapping name -> (typename, qos)')
        plan: list[tuple[str, str, QosProfile]] = []
        for topic, spec in topics.items():
            if not isinstance(topic, str) or not _TOPIC_RE.match(topic) or topic.endswith('/'):
                raise ValueError(f'topics: {topic!r} is not an absolute ROS topic name '
                                 'like "/joint_states"')
            if not isinstance(spec, tuple) or len(spec) != 2:
                raise ValueError(f'topics[{topic!r}] must be (typename, qos_profile), '
                                 f'got {spec!r}')
            typename, qos = spec
            if typename not in TYPESTORE.fielddefs:
                raise ValueError(f'topics[{topic!r}]: unknown ROS 2 Jazzy type {typename!r}')
            if isinstance(qos, str):
                if qos not in QOS_PROFILES:
                    raise ValueError(f'topics[{topic!r}]: QoS profile must be one of '
                                     f'{sorted(QOS_PROFILES)} or a QosProfile, got {qos!r}')
                qos = QOS_PROFILES[qos]
            elif not isinstance(qos, QosProfile):
                raise ValueError(f'topics[{topic!r}]: QoS must be a profile name or QosProfile')
            plan.append((topic, typename, qos))
        custom = dict(custom_data or {})
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in custom.items()):
            raise ValueError('custom_data must map str -> str')

        self.path = Path(path)
        self._custom_data = custom
        self._ros_distro = str(ros_distro)
        self._compression = compression
        self._closed = False
        self._qos = {topic: qos for topic, _t, qos in plan}
        self._sink = _DirectSink(self.path)
        try:
            self._writer = _ChunkedWriter(self._sink, chunk_size, compression)
            self._writer.start(profile='ros2', library=LIBRARY)
            schema_ids: dict[str, int] = {}
            self._channels: dict[str, _ChannelState] = {}
            for topic, typename, qos in plan:
                if typename not in schema_ids:
                    schema_ids[typename] = self._writer.register_schema(
                        name=typename, encoding='ros2msg', data=msgdef(typename).encode())
                channel_id = self._writer.register_channel(
                    topic=topic, message_encoding='cdr', schema_id=schema_ids[typename],
                    metadata={'offered_qos_profiles': qos_yaml([qos]),
                              'topic_type_hash': type_hash(typename)})
                self._channels[topic] = _ChannelState(channel_id, typename)
        except BaseException:
            self._closed = True
            self._sink.close()
            raise
        self._start_ns: int | None = None
        self._end_ns = 0

    # ----------------------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        """Tell whether :meth:`close` has run."""
        return self._closed

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written so far per topic."""
        return {topic: ch.count for topic, ch in self._channels.items()}

    def _channel(self, topic: str, log_time_ns: Any) -> tuple[_ChannelState, int]:
        if self._closed:
            raise ValueError(f'cannot write to {self.path}: the recorder is closed')
        ch = self._channels.get(topic)
        if ch is None:
            raise ValueError(f'topic must be one of {sorted(self._channels)}, got {topic!r}')
        t = log_time_ns if type(log_time_ns) is int and 0 <= log_time_ns < _TIME_LIMIT \
            else _check_time(log_time_ns, 'log_time_ns')
        if t < ch.last_ns:
            raise ValueError(f'log_time_ns for {topic} went backwards: {t} < {ch.last_ns}')
        return ch, t

    def write(self, topic: str, msg: Any, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """
        Serialise ``msg`` (CDR) and append it to ``topic`` at ``log_time_ns`` (ns).

        ``publish_time_ns`` defaults to the log time. Raises ValueError for an unknown topic,
        a message of another type, a bad or decreasing time; nothing is written then.
        """
        ch = self._channels.get(topic)
        if (publish_time_ns is None and ch is not None and type(log_time_ns) is int
                and ch.last_ns <= log_time_ns and 0 <= log_time_ns < _TIME_LIMIT
                and not self._closed
                and getattr(msg, '__msgtype__', None) == ch.typename):
            # the common case in one piece (the checks below pass): serialise and append
            t = log_time_ns
            data = ch.serialize(msg)
            ch.last_ns = t
            seq = ch.count = ch.count + 1
            w = self._writer
            chunk = w._chunk
            if chunk and w._chunk_end_ns <= t:  # (`_ChunkedWriter.add_message` inlined)
                # (a non-empty chunk: start times unchanged, as t >= the chunk's end time)
                cid = ch.id
                index = w._chunk_index.get(cid)
                if index is None:
                    w._chunk_index[cid] = [t, len(chunk)]
                else:
                    index += (t, len(chunk))
                w._chunk_end_ns = t
                chunk += _MESSAGE_HEAD.pack(_OP_MESSAGE, 22 + len(data), cid, seq, t, t)
                chunk += data
                if t > w._end_ns:
                    w._end_ns = t
                w._message_count += 1
                w._counts[cid] += 1
                if len(chunk) >= w._chunk_size:
                    w.flush()
            else:
                w.add_message(ch.id, t, data, t, seq)
            if self._start_ns is None or t < self._start_ns:
                self._start_ns = t
            if t > self._end_ns:
                self._end_ns = t
            return
        ch, t = self._channel(topic, log_time_ns)
        if getattr(msg, '__msgtype__', None) != ch.typename:
            got = getattr(msg, '__msgtype__', type(msg).__name__)
            raise ValueError(f'msg for {topic} must be a {ch.typename}, got {got}')
        data = ch.serialize(msg)
        self._append(ch, t, data, publish_time_ns)

    def write_many(self, items: Iterable[tuple[str, Any, int]]) -> None:
        """
        Write each (topic, msg, log_time_ns) of ``items`` in order, as :meth:`write` would.

        The same file bytes, checks and errors as ``for t, m, ns in items: write(t, m, ns)``:
        ``items`` is consumed one message at a time, so when a message is refused
        (ValueError: unknown topic, a message of another type, a bad or decreasing time,
        or a closed recorder) the messages before it are written, nothing of it, and an
        iterator passed in is left just past it (``Runner.flush_recording`` keeps the rest
        queued).  The common message (a known topic, a message of its type, a time not
        before any written one, an open chunk) is appended in one loop with the writer's
        state held in locals; anything else goes through :meth:`write`.
        """
        it = iter(items)
        if self._closed:
            for topic, msg, t in it:
                self.write(topic, msg, t)  # (raises at the first one)
            return
        w = self._writer
        channels = self._channels
        cindex = w._chunk_index
        limit = w._chunk_size
        limit_ns = _TIME_LIMIT
        pack = _MESSAGE_HEAD.pack
        chunk = w._chunk
        end = w._end_ns  # the latest log time written (also the open chunk's end time)
        n = 0  # messages appended since the writer's state was last stored
        try:
            for topic, msg, t in it:
                ch = channels.get(topic)
                if (ch is None or type(t) is not int or not end <= t < limit_ns
                        or not chunk or getattr(msg, '__msgtype__', None) != ch.typename):
                    # anything unusual, the first message and the first of a chunk: the
                    # general path, with the writer's state stored before and read after
                    if n:
                        self._store_batch_state(end, n)
                        n = 0
                    self.write(topic, msg, t)
                    chunk = w._chunk
                    cindex = w._chunk_index
                    end = w._end_ns
                    continue
                # (t >= every written log time: the topic's last time, 0, the chunk's end)
                fast = ch.fast  # (`ch.serialize` without the call in between)
                if fast is None:
                    data = ch.general(msg)
                else:
                    try:
                        data = fast(msg)  # (bytes, or a list of their parts)
                        if type(data) is not bytes:
                            data = b''.join(data)
                    except ch.fallback:  # (evaluated only when raised)
                        data = ch.general(msg)  # (bytes or a memoryview)
                ch.last_ns = t
                seq = ch.count = ch.count + 1
                cid = ch.id
                index = cindex.get(cid)
                if index is None:
                    cindex[cid] = [t, len(chunk)]
                else:
                    index += (t, len(chunk))
                chunk += pack(_OP_MESSAGE, 22 + len(data), cid, seq, t, t)
                chunk += data
                end = t
                n += 1
                if len(chunk) >= limit:
                    self._store_batch_state(end, n)
                    n = 0
                    w.flush()
                    chunk = w._chunk
                    cindex = w._chunk_index
        finally:
            if n:
                self._store_batch_state(end, n)

    def _store_batch_state(self, end: int, n: int) -> None:
        """Store `write_many`'s local state: ``n`` messages appended, the last at ``end`` ns."""
        w = self._writer
        w._chunk_end_ns = w._end_ns = self._end_ns = end
        w._message_count += n
        counts = w._counts
        for c in self._channels.values():  # (the writer's count is the topic's)
            counts[c.id] = c.count

    def write_serialized(self, topic: str, data: bytes | memoryview, log_time_ns: int,
                         publish_time_ns: int | None = None) -> None:
        """Append already CDR-serialised bytes to ``topic`` (same checks as :meth:`write`)."""
        ch, t = self._channel(topic, log_time_ns)
        if len(data) < 4 or bytes(data[:2]) not in (b'\x00\x00', b'\x00\x01'):
            raise ValueError('data must be CDR bytes starting with an encapsulation header')
        self._append(ch, t, data, publish_time_ns)

    def _append(self, ch: _ChannelState, t: int, data: Any, publish_time_ns: Any) -> None:
        pt = t if publish_time_ns is None else _check_time(publish_time_ns, 'publish_time_ns')
        ch.last_ns = t
        ch.count += 1
        self._writer.add_message(channel_id=ch.id, log_time=t, data=data, publish_time=pt,
                                 sequence=ch.count)
        if self._start_ns is None or t < self._start_ns:
            self._start_ns = t
        if t > self._end_ns:
            self._end_ns = t

    def flush(self, fsync: bool = False) -> None:
        """Finish the current chunk and hand it to the OS (optionally fsync to disk)."""
        if self._closed:
            return
        self._writer.flush()
        if fsync:
            self._sink.fsync()

    def rosbag2_metadata(self) -> str:
        """Return the rosbag2 ``serialized_metadata`` YAML (BagMetadata, version 9)."""
        start = self._start_ns or 0
        duration = max(0, self._end_ns - start) if self._start_ns is not None else 0
        total = sum(ch.count for ch in self._channels.values())
        name = self.path.name
        meta = {
            'version': 9,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': total,
            'topics_with_message_count': [
                {'topic_metadata': {'name': topic, 'type': ch.typename,
                                    'serialization_format': 'cdr',
                                    'offered_qos_profiles': [self._qos[topic].to_dict()],
                                    'type_description_hash': type_hash(ch.typename)},
                 'message_count': ch.count}
                for topic, ch in self._channels.items()
            ],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [name],
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': total}],
            'custom_data': self._custom_data or None,
            'ros_distro': self._ros_distro,
        }
        return '\n'.join(_yaml_lines(meta))

    def close(self) -> None:
        """Finish the file: last chunk, rosbag2 metadata record, summary, footer (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.flush()
            self._writer.add_metadata('rosbag2', {'serialized_metadata': self.rosbag2_metadata()})
            self._writer.finish()
        finally:
            self._sink.close()

    def __enter__(self) -> McapRecorder:
        """Return self; the file is closed on exit, also on exceptions."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the file."""
        self.close()

    def __del__(self) -> None:
        """Finish the file if the owner forgot to close it."""
        try:
            if not getattr(self, '_closed', True):
                self.close()
        except Exception:  # pragma: no cover - best effort during interpreter shutdown
            pass


# ============================================================================================
# reading


class RecordedMessage(NamedTuple):
    """One decoded message: topic, ROS type name, log time (ns) and the rosbags message."""

    topic: str
    typename: str
    log_time_ns: int
    msg: Any


class TopicSummary(NamedTuple):
    """Per-topic facts from an MCAP summary."""

    typename: str
    message_count: int
    offered_qos_profiles: str
    type_hash: str


class BagSummary(NamedTuple):
    """What an MCAP file holds (from its summary section)."""

    profile: str
    library: str
    topics: dict[str, TopicSummary]
    message_count: int
    start_ns: int
    end_ns: int
    chunk_count: int
    compression: set[str]
    metadata: dict[str, dict[str, str]]


@dataclass
class ReadStats:
    """
    What :func:`read_messages` met on the way (filled while it iterates; all counts per topic).

    ``topics``: every topic of the log -> [type name, message count] (from the summaries, or
    counted while streaming a file without one); ``fallback_decoded``: messages that ``rosbags``
    refused and ``mcap_ros2`` decoded; ``skipped``: messages neither decoder could read;
    ``skipped_channels``: topics skipped whole (no usable definition or encoding) -> why;
    ``truncated``: files whose end is missing (read up to their last complete record).
    """

    topics: dict[str, list[Any]] = dataclasses.field(default_factory=dict)
    fallback_decoded: dict[str, int] = dataclasses.field(default_factory=dict)
    skipped: dict[str, int] = dataclasses.field(default_factory=dict)
    skipped_channels: dict[str, str] = dataclasses.field(default_factory=dict)
    truncated: list[str] = dataclasses.field(default_factory=list)

    def count_topic(self, topic: str, typename: str, count: int) -> None:
        """Add ``count`` messages of ``typename`` on ``topic`` to :attr:`topics`."""
        entry = self.topics.setdefault(topic, [typename, 0])
        entry[1] += count

    def topics_of_type(self, typename: str) -> dict[str, int]:
        """Return {topic: message count} of the topics of ``typename``."""
        return {t: n for t, (ty, n) in sorted(self.topics.items()) if ty == typename}

    def to_dict(self) -> dict[str, Any]:
        """Return the counts as plain JSON types (for reports)."""
        return {'fallback_decoded': dict(self.fallback_decoded), 'skipped': dict(self.skipped),
                'skipped_channels': dict(self.skipped_channels),
                'truncated_files': list(self.truncated)}


def _mcap_files(path: Path) -> list[Path]:
    """
    Return the MCAP files of ``path`` in reading order: the file, or a bag directory's files.

    A directory with ``metadata.yaml`` gives its ``relative_file_paths`` (split bags, in
    order); one without (split files that need ``ros2 bag reindex``) gives its ``*.mcap`` in
    name order, each read on its own (from its summary, else by streaming it).
    """
    if path.is_dir():
        files = sorted(path.glob('*.mcap'), key=_split_order)
        meta = path / 'metadata.yaml'
        if meta.exists():
            from ruamel.yaml import YAML

            try:
                info = YAML(typ='safe', pure=True).load(meta.read_text()) or {}
                rel = (info.get('rosbag2_bagfile_information') or {}).get(
                    'relative_file_paths') or []
            except Exception as exc:  # unreadable metadata: use the files that are there
                _log.warning('%s: unreadable metadata.yaml (%s); reading its *.mcap files',
                             path, type(exc).__name__)
                rel = []
            listed = [path / Path(x).name for x in rel if str(x).endswith('.mcap')]
            if listed and all(f.exists() for f in listed):
                files = listed
        if not files:
            other = sorted(p.name for p in path.iterdir() if p.suffix in ('.db3', '.bag'))
            hint = f' (found {other}: only MCAP storage is read; convert with ' \
                   "'ros2 bag convert')" if other else ''
            raise ValueError(f'{path}: a directory without .mcap files{hint}')
        return files
    if not path.exists():
        raise FileNotFoundError(f'no such MCAP file: {path}')
    return [path]


def _split_order(path: Path) -> tuple[str, int, str]:
    """Sort key: ``name_10.mcap`` after ``name_9.mcap`` (rosbag2's split-file names)."""
    m = re.fullmatch(r'(.*?)(\d+)', path.stem)
    return (m.group(1), int(m.group(2)), path.name) if m else (path.stem, -1, path.name)


def _check_mcap(file: Path) -> None:
    """Raise a one-line ValueError unless ``file`` starts with the MCAP magic."""
    with open(file, 'rb') as fh:
        head = fh.read(len(MCAP0_MAGIC))
    if not head:
        raise ValueError(f'{file}: empty file (0 bytes), not an MCAP log')
    if head != MCAP0_MAGIC:
        raise ValueError(f'{file}: not an MCAP file (starts with {head!r}, expected the '
                         'MCAP magic b"\\x89MCAP0\\r\\n"; rosbag2 sqlite3 bags are not read)')


_DTYPES = {'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'uint8': np.uint8,
           'int8': np.int8, 'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32,
           'uint32': np.uint32, 'int64': np.int64, 'uint64': np.uint64,
           'float32': np.float32, 'float64': np.float64}


def _to_store_message(value: Any, store: Any, typename: str) -> Any:
    """Convert an ``mcap_ros2`` decoded message into the ``rosbags`` class of ``store``."""
    _consts, fields = store.fielddefs[typename]
    return store.types[typename](**{
        name: _to_store_field(getattr(value, name), nodetype, desc, store)
        for name, (nodetype, desc) in fields})


def _to_store_field(value: Any, nodetype: Any, desc: Any, store: Any) -> Any:
    if nodetype == Nodetype.BASE:
        return value
    if nodetype == Nodetype.NAME:
        return _to_store_message(value, store, desc)
    (subtype, subdesc), _length = desc
    if subtype == Nodetype.BASE and subdesc[0] in _DTYPES:
        dtype = _DTYPES[subdesc[0]]
        if isinstance(value, (bytes, bytearray, memoryview)):
            return np.frombuffer(bytes(value), dtype=dtype).copy()
        return np.asarray(list(value), dtype=dtype)
    return [_to_store_field(v, subtype, subdesc, store) for v in value]


class _Decoders:
    """
    Per-file decoding with two decoders.

    ``rosbags`` with the file's own schemas (the Jazzy store where they match) first,
    ``mcap_ros2`` for what ``rosbags`` refuses.
    """

    def __init__(self, stats: ReadStats) -> None:
        self._store = get_typestore(Stores.EMPTY)
        self._by_schema: dict[int, tuple[Any, str] | None] = {}
        self._fallback: dict[int, Any] = {}
        self._stats = stats

    def for_channel(self, schema: Schema | None, channel: Channel) -> tuple[Any, str] | None:
        """Return (typestore or None, typename) to decode the channel, or None to skip it."""
        if channel.message_encoding != 'cdr' or schema is None:
            self._skip_channel(channel, f'message encoding {channel.message_encoding!r}'
                               if channel.message_encoding != 'cdr' else 'no schema')
            return None
        if schema.id in self._by_schema:
            return self._by_schema[schema.id]
        name = schema.name
        text = schema.data.decode('utf-8', errors='replace')
        result: tuple[Any, str] | None = None
        if name in TYPESTORE.fielddefs and schema.encoding == 'ros2msg' and text == msgdef(name):
            result = (TYPESTORE, name)
        else:
            try:
                if schema.encoding == 'ros2msg' and text.strip():
                    types = get_types_from_msg(text, name)
                elif schema.encoding == 'ros2idl' and text.strip():
                    types = get_types_from_idl(text)
                else:
                    types = {}
                if types:
                    store = self._store
                    try:
                        store.register(types)
                    except Exception:
                        store = get_typestore(Stores.EMPTY)
                        store.register(types)
                    result = (store, name) if name in store.fielddefs else None
            except Exception as exc:  # unparsable definition: fall back below
                _log.info('rosbags cannot parse schema %s (%s); trying mcap_ros2',
                          name, type(exc).__name__)
            if result is None and name in TYPESTORE.fielddefs:
                result = (TYPESTORE, name)
            if result is None and text.strip() and self._mcap_ros2(schema) is not None:
                result = (None, name)  # mcap_ros2 only; messages are its dynamic objects
        if result is None:
            self._skip_channel(channel, f'no usable definition of {name}')
        self._by_schema[schema.id] = result
        return result

    def _skip_channel(self, channel: Channel, why: str) -> None:
        if channel.topic not in self._stats.skipped_channels:
            _log.warning('skipping topic %s: %s', channel.topic, why)
            self._stats.skipped_channels[channel.topic] = why

    def _mcap_ros2(self, schema: Schema) -> Any:
        if schema.id not in self._fallback:
            try:
                from mcap_ros2.decoder import DecoderFactory

                with contextlib.redirect_stdout(io.StringIO()):  # its parser prints errors
                    self._fallback[schema.id] = DecoderFactory().decoder_for('cdr', schema)
            except Exception as exc:
                _log.info('mcap_ros2 cannot use schema %s either (%s)', schema.name, exc)
                self._fallback[schema.id] = None
        return self._fallback[schema.id]

    def decode(self, dec: tuple[Any, str], schema: Schema, topic: str, data: bytes) -> Any:
        """Return the decoded message, or None (counted in the stats) if no decoder reads it."""
        store, typename = dec
        first_error: Exception | None = None
        if store is not None:
            try:
                return store.deserialize_cdr(data, typename)
            except Exception as exc:
                first_error = exc
        fallback = self._mcap_ros2(schema)
        if fallback is not None:
            try:
                value = fallback(data)
                if store is None:
                    return value
                msg = _to_store_message(value, store, typename)
                if self._stats.fallback_decoded.get(topic, 0) == 0:
                    _log.warning('%s: rosbags refused a %s message (%s); decoded with '
                                 'mcap_ros2 instead (counted in fallback_decoded)',
                                 topic, typename, first_error)
                self._stats.fallback_decoded[topic] = \
                    self._stats.fallback_decoded.get(topic, 0) + 1
                return msg
            except Exception as exc:
                first_error = first_error or exc
        if self._stats.skipped.get(topic, 0) == 0:
            _log.warning('%s: cannot decode a %s message (%s); skipped (counted in skipped)',
                         topic, typename, first_error)
        self._stats.skipped[topic] = self._stats.skipped.get(topic, 0) + 1
        return None


def _iter_file(fh: io.BufferedReader, topics: set[str] | None, path: Path, stats: ReadStats,
               ) -> Iterator[tuple[Schema | None, Channel, Message]]:
    reader = make_reader(fh)
    try:
        summary = reader.get_summary()
    except Exception:
        summary = None
    if summary is not None and summary.chunk_indexes:
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        for cid, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            stats.count_topic(channel.topic, schema.name if schema else '', counts.get(cid, 0))
        yield from reader.iter_messages(topics=sorted(topics) if topics is not None else None,
                                        log_time_order=True)
        return
    # no summary (interrupted file, or split files that need reindexing): stream it
    fh.seek(0)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    seen = 0
    records = StreamReader(fh, skip_magic=False).records
    while True:
        try:
            record = next(records)
        except StopIteration:
            return
        except Exception as exc:
            _log.warning('%s is truncated (%s): read the %s messages up to its last complete '
                         'record', path, type(exc).__name__, seen)
            stats.truncated.append(str(path))
            return
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
            schema = schemas.get(record.schema_id)
            stats.count_topic(record.topic, schema.name if schema else '', 0)
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                continue
            stats.topics[channel.topic][1] += 1
            seen += 1
            if topics is not None and channel.topic not in topics:
                continue
            yield schemas.get(channel.schema_id), channel, record


def read_messages(path: str | os.PathLike[str], topics: Iterable[str] | None = None,
                  stats: ReadStats | None = None) -> Iterator[RecordedMessage]:
    """
    Yield (topic, typename, log_time_ns, msg) from a ROS 2 MCAP file or rosbag2 directory.

    Reads single files, bag folders with ``metadata.yaml`` (split bags in the listed order)
    and folders of split files without metadata. Messages come in log-time order per file
    (file order for a file without summary, which is streamed). Decoding uses ``rosbags``
    with the definitions embedded in the file, so bags from ``ros2 bag record`` work; a
    message ``rosbags`` refuses (e.g. trailing bytes after the CDR content) is decoded by
    ``mcap_ros2`` into the same ``rosbags`` class, else skipped; topics whose type neither
    can decode are skipped. A truncated file yields what it holds, with one warning. All of
    this is never fatal and is counted in ``stats`` (a :class:`ReadStats`, filled while
    iterating). An empty, garbage or non-MCAP file raises a one-line ValueError.
    ``topics=None`` reads all.
    """
    wanted = None
    if topics is not None:
        if isinstance(topics, str):
            raise ValueError('topics must be an iterable of topic names, not a str')
        wanted = set(topics)
    stats = stats if stats is not None else ReadStats()
    files = _mcap_files(Path(path))
    for file in files:
        _check_mcap(file)
    for file in files:
        decoders = _Decoders(stats)
        with open(file, 'rb') as fh:
            for schema, channel, message in _iter_file(fh, wanted, file, stats):
                dec = decoders.for_channel(schema, channel)
                if dec is None:
                    continue
                msg = decoders.decode(dec, schema, channel.topic, message.data)
                if msg is not None:
                    yield RecordedMessage(channel.topic, dec[1], message.log_time, msg)


def summarize(path: str | os.PathLike[str]) -> BagSummary:
    """
    Return the header, per-topic counts, time range and metadata of a finished MCAP file.

    Raises ValueError (one line) for a file that is not MCAP, or has no readable summary
    (an interrupted recording: read it with :func:`read_messages`).
    """
    path = Path(path)
    _check_mcap(path)
    try:
        with open(path, 'rb') as fh:
            reader = make_reader(fh)
            header = reader.get_header()
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                raise ValueError(f'{path} has no summary/statistics (interrupted recording?)')
            stats = summary.statistics
            topics = {}
            for cid, ch in summary.channels.items():
                schema = summary.schemas.get(ch.schema_id)
                topics[ch.topic] = TopicSummary(
                    schema.name if schema else '', stats.channel_message_counts.get(cid, 0),
                    ch.metadata.get('offered_qos_profiles', ''),
                    ch.metadata.get('topic_type_hash', ''))
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    except ValueError:
        raise
    except Exception as exc:  # mcap's EndOfFile, RecordLengthLimitExceeded, struct errors...
        raise ValueError(f'{path} has no readable summary ({type(exc).__name__}: truncated or '
                         'damaged file?)') from None
    return BagSummary(header.profile, header.library, topics, stats.message_count,
                      stats.message_start_time, stats.message_end_time, stats.chunk_count,
                      {c.compression for c in summary.chunk_indexes}, metadata)
