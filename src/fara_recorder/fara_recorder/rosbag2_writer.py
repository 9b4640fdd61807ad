"""A ``rosbags`` rosbag2 writer (version 9, MCAP storage) whose bags carry what rosbag2's own
recorder writes (checked against rosbag2 Jazzy: ``rosbag2_storage_mcap/src/mcap_storage.cpp``
and ``rosbag2_storage/yaml.hpp``):

- ``ros_distro``: ``$ROS_DISTRO``, else ``jazzy`` (rosbags writes ``rosbags``), in
  ``metadata.yaml`` and in the MCAP ``rosbag2`` metadata record's ``serialized_metadata``;
- ``topic_type_hash`` in each MCAP channel's metadata beside ``offered_qos_profiles`` (rosbag2's
  ``create_topic``; ``ros2 bag reindex`` reads it back); ``metadata.yaml`` has it as
  ``type_description_hash`` of each topic (rosbags writes that already). The hash is the RIHS01
  type-description hash ``rosbags`` computes from the Jazzy message definitions
  (``Typestore.hash_rihs01``); a ROS test checks it equals the ``topic_type_hash`` rclpy's graph
  reports for the suite's publishers, which is where rosbag2's recorder takes it from;
- a per-message ``publish_time``: :meth:`Rosbag2Writer.write` takes one (the recorder passes the
  header stamp where the message has one); rosbags writes the log time twice.

The records are the bytes rosbags writes; a message record and a chunk's message index are
packed with one :mod:`struct` call each instead of one small write per field (the writer thread
shares the interpreter with an in-process control loop: ~6000 messages/s).

This module is the one place that uses rosbags' writer internals (``McapWriter``'s channels,
chunk and ``bio``, ``close_chunk``, the ``write_*`` helpers of ``storage_mcap``; ``Writer``'s
``STORAGE_PLUGINS``, ``storage``, ``counts``, ``min_timestamp``, ``max_timestamp`` and
``metapath``, which its subclass here keeps up to date as ``Writer.write`` does), pinned in
requirements.lock; ``test/bringup/test_rosbag2_writer_batches.py`` and the recorder tests fail
if a rosbags release changes them.
"""

from __future__ import annotations

from collections import defaultdict
from io import BytesIO
import os
from pathlib import Path
import re
import struct
from typing import Any

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import (
    Channel,
    McapWriter,
    write_channel,
    write_record,
    write_string,
    write_uint16,
    write_uint32,
    write_uint64,
)

from fara_common.contract import DEPTHS, LATCHED

DEFAULT_ROS_DISTRO = 'jazzy'
_MESSAGE_HEAD = struct.Struct('<BQHIQQ').pack
"""A Message record (opcode 0x05) up to its data: opcode, record length, channel id, sequence,
log time, publish time."""
_MESSAGE_FIELDS = 2 + 4 + 8 + 8
"""Bytes of a Message record before its data (the record length counts them)."""
_INDEX_HEAD = struct.Struct('<BQHI').pack
"""A Message Index record (opcode 0x07) up to its entries: opcode, record length, channel id,
byte length of the entries."""


def ros_distro() -> str:
    """``$ROS_DISTRO`` if set (as rosbag2 records it), else ``jazzy``."""
    return os.environ.get('ROS_DISTRO', '').strip() or DEFAULT_ROS_DISTRO


_DISTRO_LINE = re.compile(r'^(\s*ros_distro: )rosbags$', re.MULTILINE)


def _with_distro(text: str, distro: str) -> str:
    """rosbags' metadata YAML ``text`` with its one ``ros_distro: rosbags`` line set to
    ``distro`` (a plain scalar: distro names are lowercase words)."""
    if not re.fullmatch(r'[a-z][a-z0-9_]*', distro):
        distro = DEFAULT_ROS_DISTRO
    out, n = _DISTRO_LINE.subn(lambda m: m.group(1) + distro, text)
    if n != 1:
        raise ValueError(f'expected one "ros_distro: rosbags" line in the metadata, found {n}')
    return out


class _McapStorage(McapWriter):
    """rosbags' MCAP storage with rosbag2's channel metadata and a publish time per message."""

    distro = DEFAULT_ROS_DISTRO

    def add_connection(self, connection: Any, offered_qos_profiles: str) -> None:
        metadata = BytesIO()
        for key, value in (('offered_qos_profiles', offered_qos_profiles),
                           ('topic_type_hash', connection.digest or '')):
            write_string(metadata, key)
            write_string(metadata, value)
        self.channels.append(Channel(connection.id, connection.msgtype, connection.topic,
                                     connection.ext.serialization_format, metadata.getvalue()))
        self.channel_stats[connection.id] = 0
        write_channel(self.chunk.bio, self.channels[-1], self.schemas)

    def write(self, connection: Any, timestamp: int, data: bytes | memoryview,
              publish_time: int | None = None) -> None:
        self.message_start_time = min(timestamp, self.message_start_time)
        self.message_end_time = max(timestamp, self.message_end_time)
        self.channel_stats[connection.id] += 1
        chunk = self.chunk
        chunk.message_start_time = min(timestamp, chunk.message_start_time)
        chunk.message_end_time = max(timestamp, chunk.message_end_time)
        bio = chunk.bio
        chunk.msgs[connection.id].append((timestamp, bio.tell()))
        bio.write(_MESSAGE_HEAD(0x05, _MESSAGE_FIELDS + len(data), connection.id, 0, timestamp,
                                timestamp if publish_time is None else publish_time))
        bio.write(data)
        if bio.tell() > 2**20:
            self.close_chunk()

    def write_many(self, batch: list[tuple[Any, int, bytes, int]]) -> None:
        """:meth:`write` of each ``(connection, log time, data, publish time)`` in order (the
        same bytes), the bookkeeping in local variables."""
        if not batch:
            return
        stats = self.channel_stats
        chunk = self.chunk
        bio, msgs = chunk.bio, chunk.msgs
        first, last = chunk.message_start_time, chunk.message_end_time
        lo, hi = self.message_start_time, self.message_end_time
        for connection, timestamp, data, publish_time in batch:
            if timestamp < first:
                first = timestamp
            if timestamp > last:
                last = timestamp
            cid = connection.id
            stats[cid] += 1
            msgs[cid].append((timestamp, bio.tell()))
            bio.write(_MESSAGE_HEAD(0x05, _MESSAGE_FIELDS + len(data), cid, 0, timestamp,
                                    publish_time))
            bio.write(data)
            if bio.tell() > 2**20:
                chunk.message_start_time, chunk.message_end_time = first, last
                lo, hi = min(lo, first), max(hi, last)
                self.close_chunk()
                chunk = self.chunk
                bio, msgs = chunk.bio, chunk.msgs
                first, last = chunk.message_start_time, chunk.message_end_time
        chunk.message_start_time, chunk.message_end_time = first, last
        if chunk.msgs:  # the open chunk holds messages of this batch
            lo, hi = min(lo, first), max(hi, last)
        self.message_start_time, self.message_end_time = lo, hi

    def close_chunk(self) -> None:
        """rosbags' ``McapWriter.close_chunk`` (the same bytes), each message index packed at
        once."""
        chunk = self.chunk
        rec = BytesIO()
        write_uint64(rec, chunk.message_start_time)
        write_uint64(rec, chunk.message_end_time)
        write_uint64(rec, chunk.bio.tell())
        write_uint32(rec, 0)
        compressed = self.compressor(chunk.bio.getvalue())
        write_string(rec, self.compression)
        write_uint64(rec, len(compressed))
        rec.write(compressed)
        chunk_start = self.bio.tell()
        write_record(self.bio, 0x06, rec)
        chunk_end = self.bio.tell()
        offsets: list[tuple[int, int]] = []
        for cid, msgs in chunk.msgs.items():
            offsets.append((cid, self.bio.tell()))
            n = 2 * len(msgs)
            self.bio.write(_INDEX_HEAD(0x07, 2 + 4 + 8 * n, cid, 8 * n))
            self.bio.write(struct.pack(f'<{n}Q', *(v for entry in msgs for v in entry)))
        rec = BytesIO()
        write_uint64(rec, chunk.message_start_time)
        write_uint64(rec, chunk.message_end_time)
        write_uint64(rec, chunk_start)
        write_uint64(rec, chunk_end - chunk_start)
        write_uint32(rec, len(offsets) * 10)
        for cid, offset in offsets:
            write_uint16(rec, cid)
            write_uint64(rec, offset)
        write_uint64(rec, self.bio.tell() - chunk_end)
        write_string(rec, self.compression)
        write_uint64(rec, len(compressed))
        write_uint64(rec, chunk.bio.tell())
        self.chunks.append(rec)
        self.chunk = type(chunk)(2**63 - 1, 0, BytesIO(), defaultdict(list))

    def close(self, version: int, metadata: str) -> None:
        super().close(version, _with_distro(metadata, self.distro))


def offered_qos(role: str) -> list[Any]:
    """The ``offered_qos_profiles`` of a connection of QoS ``role``: what the suite's publishers
    of that role offer (:mod:`fara_common.ros.qos`: reliable, keep last the role's depth,
    transient local for a latched topic), written as rosbags describes it, for a replay."""
    latched, depth = role == LATCHED, DEPTHS[role]
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    zero = QosTime(sec=0, nsec=0)
    durability = QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE
    return [Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE, durability, zero, zero,
                QosLiveliness.AUTOMATIC, zero, False)]


class Rosbag2Writer(Writer):
    """``rosbags.rosbag2.Writer`` (version 9, MCAP) writing bags as rosbag2 does (module doc)."""

    STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: _McapStorage}

    def __init__(self, path: Path | str) -> None:
        super().__init__(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.distro = ros_distro()

    def open(self) -> None:
        super().open()
        assert isinstance(self.storage, _McapStorage)
        self.storage.distro = self.distro

    def write(self, connection: Any, timestamp: int, data: bytes | memoryview,
              publish_time: int | None = None) -> None:
        """Write one message with its log time and (default: the log time) publish time, ns."""
        storage = self.storage
        assert isinstance(storage, _McapStorage)
        storage.write(connection, timestamp, data, publish_time)
        self.counts[connection.id] += 1
        self.min_timestamp = min(timestamp, self.min_timestamp)
        self.max_timestamp = max(timestamp, self.max_timestamp)

    def write_many(self, batch: list[tuple[Any, int, bytes, int]]) -> None:
        """:meth:`write` of each ``(connection, log time, data, publish time)`` in order."""
        if not batch:
            return
        storage = self.storage
        assert isinstance(storage, _McapStorage)
        storage.write_many(batch)
        counts = self.counts
        for connection, _, _, _ in batch:
            counts[connection.id] += 1
        stamps = [entry[1] for entry in batch]
        self.min_timestamp = min(min(stamps), self.min_timestamp)
        self.max_timestamp = max(max(stamps), self.max_timestamp)

    def flush(self) -> None:
        """Write the open chunk out now (if it holds messages), so a killed writer loses at
        most what came after."""
        storage = self.storage
        assert isinstance(storage, _McapStorage)
        if storage.chunk.msgs:
            storage.close_chunk()
            storage.bio.flush()

    def close(self) -> None:
        super().close()
        text = self.metapath.read_text(encoding='utf-8')
        tmp = self.metapath.with_suffix('.yaml.tmp')
        tmp.write_text(_with_distro(text, self.distro), 'utf8')
        tmp.replace(self.metapath)
