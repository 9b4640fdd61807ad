"""Byte layouts of the suite's fixed-layout messages, found with a sentinel message serialised by
``rosbags`` itself, and the vectorised decoding of a topic with them.

The messages of a topic share one CDR layout (same joint names, same sequence lengths), so the
numbers sit at the same byte offsets in every message. For the first message of each layout:

1. ``rosbags`` decodes it (``Stores.ROS2_JAZZY``; trailing bytes after the last field, which
   Fast DDS leaves after an empty sequence, are tolerated and counted);
2. a *sentinel* copy of it is built: the same names and lengths, the stamp replaced by a
   distinctive (sec, nanosec) pair and every float64 sequence by distinctive values; ``rosbags``
   serialises it, and the offsets of the stamp and of each sequence are where those byte
   patterns occur (each exactly once, or the layout is refused);
3. every message of the same length whose other (structural) bytes equal the first message's is
   decoded at once with :func:`numpy.frombuffer` at those offsets; the values read from the
   first message are compared with ``rosbags``' own decoding of it.

There is no hand-written CDR walker: the offsets are ``rosbags``' serialisation's. Messages of
another layout are decoded the same way with their own sentinel; beyond ``MAX_TEMPLATES``
layouts per length, one by one. No per-message object is kept.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
import dataclasses
from typing import Any, NamedTuple

import numpy as np

from fara_common import JOINT_NAMES
from fara_common.mathutil import FloatArray

IntArray = np.ndarray
MAX_TEMPLATES = 8
"""Layouts per message length decoded vectorised; messages beyond that are decoded singly."""


class LayoutError(ValueError):
    """A message cannot be decoded as its type, or its numbers cannot be located."""


class MessageSpec(NamedTuple):
    stamp: tuple[str, ...] | None
    """Attribute path of the builtin_interfaces/Time stamp, or None."""
    floats: tuple[str, ...]
    """float64 sequences read per joint."""


SPECS: dict[str, MessageSpec] = {
    'sensor_msgs/msg/JointState': MessageSpec(('header', 'stamp'),
                                              ('position', 'velocity', 'effort')),
    'std_msgs/msg/Float64MultiArray': MessageSpec(None, ('data',)),
    'rosgraph_msgs/msg/Clock': MessageSpec(('clock',), ()),
}
"""The message types decoded vectorised."""


class Layout(NamedTuple):
    stamp: int | None
    """Byte offset of the stamp (sec int32, nanosec uint32 little-endian), or None."""
    fields: tuple[tuple[int, int], ...]
    """(byte offset, count) of each float64 sequence of :attr:`MessageSpec.floats`."""
    end: int
    """Serialised length; a message longer than this carries trailing bytes."""
    names: tuple[str, ...] | None
    """JointState joint names, else None."""


_TYPESTORE: Any = None


def typestore() -> Any:
    """The ``rosbags`` typestore of ROS 2 Jazzy (built once)."""
    from rosbags.typesys import Stores, get_typestore

    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def decode_prefix(buf: bytes, msgtype: str) -> tuple[Any, int]:
    """``rosbags``' decoding of ``buf`` and the length of the CDR it used (``len(buf)`` minus
    any trailing bytes). LayoutError if ``rosbags`` cannot decode it."""
    ts = typestore()
    if len(buf) < 4 or bytes(buf[:2]) != b'\x00\x01':
        raise LayoutError('not little-endian CDR')
    msgdef = ts.get_msgdef(msgtype)
    try:
        msg, pos = msgdef.deserialize_cdr_le(memoryview(buf)[4:], 0, msgdef.cls, ts)
    except Exception as exc:  # noqa: BLE001 - struct.error, UnicodeDecodeError, IndexError...
        raise LayoutError(f'rosbags cannot deserialize it: {type(exc).__name__}: {exc}') from exc
    if pos + 4 > len(buf):
        raise LayoutError(f'message of {len(buf)} bytes ends inside a field')
    return msg, pos + 4


_STAMP_SENTINEL = (0x5A173C2D, 0x1B2C3D4E)
"""(sec, nanosec) of the sentinel stamp: a byte pattern no structural field produces."""


def _sentinel_values(field: int, n: int) -> np.ndarray:
    """``n`` distinctive finite float64 for float field ``field`` (fixed, reproducible)."""
    bits = np.random.default_rng(0x5E27 + field).integers(0, 2**52, n, dtype=np.int64)
    return (np.int64(0x3FF) << np.int64(52) | bits).view(np.float64)  # in [1, 2), full mantissa


def _replace(msg: Any, path: tuple[str, ...], value: Any) -> Any:
    if len(path) == 1:
        return dataclasses.replace(msg, **{path[0]: value})
    return dataclasses.replace(msg, **{path[0]: _replace(getattr(msg, path[0]), path[1:], value)})


def _find_once(buf: bytes, pattern: bytes, what: str) -> int:
    pos = buf.find(pattern)
    if pos < 0 or buf.find(pattern, pos + 1) >= 0:
        raise LayoutError(f'the sentinel {what} does not occur exactly once in the serialised '
                          'message')
    return pos


def layout_of(msg: Any, msgtype: str) -> Layout:
    """The layout of ``msg`` (a ``rosbags`` message of ``msgtype``), from its sentinel copy
    serialised by ``rosbags``."""
    ts = typestore()
    spec = SPECS[msgtype]
    sentinel = msg
    if spec.stamp is not None:
        time_cls = ts.types['builtin_interfaces/msg/Time']
        sentinel = _replace(sentinel, spec.stamp, time_cls(sec=_STAMP_SENTINEL[0],
                                                           nanosec=_STAMP_SENTINEL[1]))
    patterns = []
    for i, name in enumerate(spec.floats):
        vals = _sentinel_values(i, len(getattr(msg, name)))
        sentinel = dataclasses.replace(sentinel, **{name: vals})
        patterns.append(vals.astype('<f8').tobytes())
    buf = bytes(ts.serialize_cdr(sentinel, msgtype, little_endian=True))
    stamp = None
    if spec.stamp is not None:
        stamp = _find_once(buf, np.array(_STAMP_SENTINEL, '<u4').tobytes(), 'stamp')
    fields = []
    for name, pattern in zip(spec.floats, patterns, strict=True):
        n = len(pattern) // 8
        fields.append((_find_once(buf, pattern, name) if n else 0, n))
    names = tuple(msg.name) if msgtype == 'sensor_msgs/msg/JointState' else None
    return Layout(stamp, tuple(fields), len(buf), names)


def template_rows(msg: Any, msgtype: str, k: int) -> tuple[np.ndarray, Layout]:
    """``k`` copies of the CDR bytes of ``msg`` (one per row) and their layout."""
    buf = bytes(typestore().serialize_cdr(msg, msgtype, little_endian=True))
    return np.tile(np.frombuffer(buf, np.uint8), (k, 1)), layout_of(msg, msgtype)


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 10**9 + int(stamp.nanosec)


def _reference(msg: Any, msgtype: str) -> tuple[int | None, list[FloatArray]]:
    """Stamp and float fields of a message decoded by ``rosbags`` (the cross-check)."""
    spec = SPECS[msgtype]
    stamp = None
    if spec.stamp is not None:
        obj = msg
        for attr in spec.stamp:
            obj = getattr(obj, attr)
        stamp = _stamp_ns(obj)
    return stamp, [np.asarray(getattr(msg, f), float) for f in spec.floats]


def columns(layout: Layout, msgtype: str) -> list[list[int] | None]:
    """Per float field, the columns holding joint1..3 (None: field empty -> NaN)."""
    out: list[list[int] | None] = []
    if msgtype == 'sensor_msgs/msg/JointState':
        names = list(layout.names or ())
        if names[:3] == list(JOINT_NAMES):
            cols = [0, 1, 2]
        elif set(JOINT_NAMES) <= set(names):
            cols = [names.index(j) for j in JOINT_NAMES]
        else:
            raise LayoutError(f'joint names {names} do not include {", ".join(JOINT_NAMES)}')
        for fname, (_, n) in zip(SPECS[msgtype].floats, layout.fields, strict=True):
            if n == 0:
                out.append(None)
            elif n != len(names):
                raise LayoutError(f'{fname} has {n} values for {len(names)} joint names')
            else:
                out.append(cols)
    else:
        for _, n in layout.fields:
            if n != len(JOINT_NAMES):
                raise LayoutError(f'{n} values, expected {len(JOINT_NAMES)} (one per joint)')
            out.append([0, 1, 2])
    return out


def read_stamps(rows: np.ndarray, offset: int) -> IntArray:
    """Stamps (ns) at byte ``offset`` of every row (sec int32, nanosec uint32)."""
    sec = np.ascontiguousarray(rows[:, offset:offset + 4]).view('<i4')[:, 0].astype(np.int64)
    nsec = np.ascontiguousarray(rows[:, offset + 4:offset + 8]).view('<u4')[:, 0]
    return sec * 10**9 + nsec.astype(np.int64)


def read_floats(rows: np.ndarray, field: tuple[int, int]) -> FloatArray:
    """(K, n) float64 of the sequence ``field`` = (offset, n) of every row."""
    off, n = field
    return np.ascontiguousarray(rows[:, off:off + 8 * n]).view('<f8')


class Decoded(NamedTuple):
    ok: np.ndarray
    """Messages decoded."""
    stamp_ns: IntArray
    fields: list[FloatArray]
    """(K, 3) per float field, NaN where not decoded or empty."""


def _check(first: bytes, msg: Any, layout: Layout, msgtype: str) -> str | None:
    """Compare the fast read of ``first`` with ``rosbags``' decoding ``msg``; a reason or None."""
    stamp, ref = _reference(msg, msgtype)
    row = np.frombuffer(first, np.uint8)[None, :]
    if layout.stamp is not None and int(read_stamps(row, layout.stamp)[0]) != stamp:
        return 'decoded stamp disagrees with rosbags'
    for field, r in zip(layout.fields, ref, strict=True):
        if not np.array_equal(read_floats(row, field)[0], r, equal_nan=True):
            return 'decoded values disagree with rosbags'
    return None


def decode_topic(topic: str, msgtype: str, datas: Sequence[bytes], warns: list[str]) -> Decoded:
    """Decode the stamps and float fields of every message of one fixed-layout topic (see the
    module docstring); undecodable messages are skipped and summarised in ``warns``."""
    nf = len(SPECS[msgtype].floats)
    k_all = len(datas)
    ok = np.zeros(k_all, dtype=bool)
    stamps = np.zeros(k_all, dtype=np.int64)
    fields = [np.full((k_all, len(JOINT_NAMES)), np.nan) for _ in range(nf)]
    rejected: dict[str, list[int]] = {}
    trailing = 0

    def reject(reason: str, idx: Iterable[int]) -> None:
        rejected.setdefault(reason, []).extend(int(i) for i in idx)

    def fill(idx: IntArray, rows: np.ndarray, layout: Layout,
             cols: list[list[int] | None]) -> None:
        if layout.stamp is not None:
            stamps[idx] = read_stamps(rows, layout.stamp)
        for f, (field, c) in enumerate(zip(layout.fields, cols, strict=True)):
            if c is not None:
                fields[f][idx] = read_floats(rows, field)[:, c]
        ok[idx] = True

    def template(buf: bytes) -> tuple[Any, Layout, list[list[int] | None]]:
        msg, _ = decode_prefix(buf, msgtype)
        lay = layout_of(msg, msgtype)
        return msg, lay, columns(lay, msgtype)

    lengths = np.fromiter(map(len, datas), dtype=np.int64, count=k_all)
    for length in np.unique(lengths):
        pending = np.flatnonzero(lengths == length)
        templates = 0
        while pending.size:
            if templates == MAX_TEMPLATES:  # too many layouts of one length: one by one
                for i in pending:
                    try:
                        _, lay, cols = template(datas[i])
                    except LayoutError as exc:
                        reject(str(exc), [i])
                        continue
                    fill(np.array([i]), np.frombuffer(datas[i], np.uint8)[None, :], lay, cols)
                    trailing += lay.end < length
                break
            templates += 1
            first = datas[pending[0]]
            try:
                msg, lay, cols = template(first)
            except LayoutError as exc:
                reject(str(exc), [pending[0]])
                pending = pending[1:]
                continue
            rows = np.frombuffer(b''.join([datas[i] for i in pending]), np.uint8)
            rows = rows.reshape(pending.size, int(length))
            structural = np.ones(int(length), dtype=bool)
            if lay.stamp is not None:
                structural[lay.stamp:lay.stamp + 8] = False
            for off, n in lay.fields:
                structural[off:off + 8 * n] = False
            same = np.all(rows[:, structural] == rows[0, structural], axis=1)
            group, rows = pending[same], rows[same]
            reason = _check(first, msg, lay, msgtype)
            if reason is None:
                fill(group, rows, lay, cols)
                if lay.end < length:
                    trailing += group.size
            else:
                reject(reason, group)
            pending = pending[~same]

    for reason, idx in rejected.items():
        warns.append(
            f'{topic}: skipped {len(idx)} of {k_all} messages that cannot be decoded as '
            f'{msgtype} ({reason}; first at message {min(idx)})'
        )
    if trailing:
        warns.append(
            f'{topic}: {trailing} messages carry bytes after their last field (rosbags rejects '
            'them as a size mismatch; Fast DDS pads messages ending in an empty sequence); '
            'decoded the fields and ignored the extra bytes'
        )
    return Decoded(ok, stamps, fields)
