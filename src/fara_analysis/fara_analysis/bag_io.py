"""Opening the suite's rosbag2 bags (MCAP storage): the serialized messages of the suite's topics
per topic, with their log and publish times, and the bag's custom data.

A bag directory (``metadata.yaml`` + ``*.mcap``) or a bare ``.mcap`` file is read with
:mod:`rosbags`. A bag cut short (the recorder was killed: no ``metadata.yaml``, or an MCAP without
its summary and footer) still yields every complete message it holds, read with the ``mcap``
stream reader when ``rosbags`` refuses the file; the warnings say so. Input that is not a bag
raises :class:`~fara_analysis.errors.BagError` with one clear message.

The bag's custom data is read from ``Reader.storage.metadata.custom``: rosbags 0.11.9 (pinned in
requirements.lock) has no public accessor for it; ``getattr`` with a default on ``metadata`` and
``custom`` keeps a release without them from failing the read (the custom data then comes back
empty, which the recorder tests would show).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
import struct
from typing import Any, NamedTuple

from fara_analysis.errors import BagError
from fara_common.contract import TOPIC_TYPES

MCAP_MAGIC = b'\x89MCAP0\r\n'
WANTED_TYPES = TOPIC_TYPES


class Raw:
    """Serialized messages of one topic, in the order read."""

    __slots__ = ('msgtype', 'log_ns', 'data')

    def __init__(self, msgtype: str) -> None:
        self.msgtype = msgtype
        self.log_ns: list[int] = []
        self.data: list[bytes] = []


class Source(NamedTuple):
    raw: dict[str, Raw]
    custom: dict[str, str]


def _wanted_type(topic: str, msgtype: str, warns: list[str]) -> bool:
    want = WANTED_TYPES.get(topic)
    if want is None:
        return False
    if msgtype != want:
        warns.append(f'{topic}: has type {msgtype}, expected {want}; ignored')
        return False
    return True


def _read_with_rosbags(path: Path, warns: list[str]) -> Source:
    from rosbags.rosbag2 import Reader

    raw: dict[str, Raw] = {}
    with Reader(path) as reader:
        conns = [c for c in reader.connections if _wanted_type(c.topic, c.msgtype, warns)]
        by_id: dict[int, tuple[Any, Any]] = {}
        for c in conns:
            r = raw.setdefault(c.topic, Raw(c.msgtype))
            by_id[c.id] = (r.log_ns.append, r.data.append)
        if conns:
            for conn, t, data in reader.messages(connections=conns):
                app_t, app_d = by_id[conn.id]
                app_t(t)
                app_d(data)
        meta = getattr(reader.storage, 'metadata', None)
        custom = dict(getattr(meta, 'custom', None) or {})
    return Source(raw, custom)


def bag_summary(path: Path) -> tuple[dict[str, str], dict[str, int]] | None:
    """Custom data and message count per topic of a complete bag, read from its metadata
    and MCAP summary only (no message is read); None if rosbags cannot open it so."""
    from rosbags.rosbag2 import Reader, ReaderError

    try:
        with Reader(path) as reader:
            counts: dict[str, int] = {}
            for c in reader.connections:
                counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
            meta = getattr(reader.storage, 'metadata', None)
            return dict(getattr(meta, 'custom', None) or {}), counts
    except (ReaderError, OSError, ValueError, KeyError):
        return None


def _read_with_mcap_stream(path: Path, warns: list[str]) -> Source:
    """Every complete message of an MCAP file up to where it is cut short (``mcap`` package)."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Chunk, Message, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk

    raw: dict[str, Raw] = {}
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[Any, Any] | None] = {}
    count = 0
    error: Exception | None = None
    good_until = 0
    size = path.stat().st_size

    def on_record(rec: Any) -> None:
        nonlocal count
        if isinstance(rec, Schema):
            schemas[rec.id] = rec.name
        elif isinstance(rec, Channel):
            if rec.id in channels:
                return
            msgtype = schemas.get(rec.schema_id, '')
            if _wanted_type(rec.topic, msgtype, warns):
                r = raw.setdefault(rec.topic, Raw(msgtype))
                channels[rec.id] = (r.log_ns.append, r.data.append)
            else:
                channels[rec.id] = None
        elif isinstance(rec, Message):
            target = channels.get(rec.channel_id)
            if target is not None:
                target[0](rec.log_time)
                target[1](rec.data)
                count += 1

    with path.open('rb') as f:
        reader = StreamReader(f, emit_chunks=True)
        try:
            for rec in reader.records:
                if isinstance(rec, Chunk):
                    for sub in breakup_chunk(rec):
                        on_record(sub)
                else:
                    on_record(rec)
                good_until = f.tell()
        except Exception as exc:  # noqa: BLE001 - EndOfFile, struct.error, decompression errors
            error = exc
    if error is not None:
        if not schemas and not channels:
            if isinstance(error, (EndOfFile, struct.error)):
                raise BagError(f'{path}: damaged MCAP: cut short at {size} bytes, before its '
                               'first complete record')
            raise BagError(f'{path}: damaged MCAP before its first complete record '
                           f'({type(error).__name__}: {error})')
        warns.append(
            f'{path.name}: MCAP cut short at {size} bytes (no summary/footer: the recorder was '
            f'killed?); read the {count} complete messages before byte {good_until} with the '
            'mcap stream reader, the rest is lost'
        )
    return Source(raw, {})


def _read_file(path: Path, warns: list[str]) -> Source:
    try:
        size = path.stat().st_size
        with path.open('rb') as f:
            head = f.read(8)
            f.seek(max(0, size - 8))
            tail = f.read(8)
    except OSError as exc:
        raise BagError(f'{path}: cannot read: {exc.strerror}') from exc
    if size == 0:
        raise BagError(f'{path}: empty file, not an MCAP bag')
    if head != MCAP_MAGIC:
        raise BagError(f'{path}: not an MCAP file (it does not start with the MCAP magic bytes)')
    if tail == MCAP_MAGIC and path.suffix == '.mcap':
        from rosbags.rosbag2 import ReaderError

        try:
            return _read_with_rosbags(path, warns)
        except (ReaderError, ValueError, KeyError) as exc:
            warns.append(f'{path.name}: rosbags cannot read it ({exc}); trying the mcap reader')
    elif tail != MCAP_MAGIC:
        pass  # cut short: the stream reader says so in its warning
    return _read_with_mcap_stream(path, warns)


def _merge(sources: Iterable[Source]) -> Source:
    out: dict[str, Raw] = {}
    custom: dict[str, str] = {}
    for src in sources:
        custom.update(src.custom)
        for topic, r in src.raw.items():
            if topic not in out:
                out[topic] = r
            else:
                out[topic].log_ns.extend(r.log_ns)
                out[topic].data.extend(r.data)
    return Source(out, custom)


def _reason(exc: Exception) -> str:
    """Why a bag could not be read, in one line: an OS error as ``PATH: no such file or
    directory`` (not Python's ``[Errno 2] ...``)."""
    if isinstance(exc, OSError) and exc.strerror:
        why = exc.strerror[:1].lower() + exc.strerror[1:]
        return f'{exc.filename}: {why}' if exc.filename else why
    return str(exc)


def open_bag(path: Path, warns: list[str]) -> Source:
    if not path.exists():
        raise BagError(f'{path}: no such file or directory')
    if not path.is_dir():
        return _read_file(path, warns)
    mcaps = sorted(path.glob('*.mcap'))
    if (path / 'metadata.yaml').is_file():
        from rosbags.rosbag2 import ReaderError

        try:
            return _read_with_rosbags(path, warns)
        except (ReaderError, FileNotFoundError, ValueError, KeyError) as exc:
            if not mcaps:
                raise BagError(f'{path}: cannot read the bag: {_reason(exc)}') from exc
            warns.append(f'{path.name}: rosbags cannot read the bag ({_reason(exc)}); reading '
                         f'{", ".join(p.name for p in mcaps)} directly')
    elif mcaps:
        warns.append(f'{path.name}: no metadata.yaml (the recorder did not close the bag: '
                     f'killed?); reading {", ".join(p.name for p in mcaps)} directly')
    else:
        raise BagError(f'{path}: a directory without metadata.yaml or .mcap file, '
                       'not a rosbag2 bag')
    return _merge(_read_file(p, warns) for p in mcaps)


