"""The plain CDR (XCDR1) wire format as rmw_fastrtps writes it: the encapsulation header, the
one alignment rule, time stamps, strings, and :class:`Layout`, what a walker finds in a message.

A serialized message is a 4-byte encapsulation header, ``00 01`` (CDR little endian) or
``00 00`` (CDR big endian) then two option bytes (ignored), followed by the fields in their
declaration order. A primitive of n bytes (4 for int32/uint32, 8 for float64) starts at an
offset that is a multiple of n counted from the byte after the encapsulation header
(:data:`ORIGIN`): :func:`align`, the one alignment helper of the package. Every offset here is
an index into the whole message, header included. A string is a uint32 length counting its NUL,
the UTF-8 bytes, the NUL; a sequence a uint32 count then its elements; padding is zero when we
write it, and never read (rclpy leaves it as it finds it).
"""

from __future__ import annotations

from collections.abc import Callable
import struct
from typing import NamedTuple

import numpy as np

from fara_common.units import to_ns

ORIGIN = 4
"""Offset of the payload: alignment counts from the byte after the encapsulation header."""
LITTLE = 1
"""``data[1]`` of CDR little endian (encapsulation ``00 01``), what every fara node writes."""
BIG = 0
"""``data[1]`` of CDR big endian (``00 00``)."""
HEADER_LE = b'\x00\x01\x00\x00'
"""The encapsulation header this package writes: CDR little endian, options 0."""

U32: dict[int, Callable[[bytes, int], tuple[int]]] = {
    LITTLE: struct.Struct('<I').unpack_from, BIG: struct.Struct('>I').unpack_from}
"""uint32 reader by byte order (``data[1]``)."""
TIME: dict[int, Callable[[bytes, int], tuple[int, int]]] = {
    LITTLE: struct.Struct('<iI').unpack_from, BIG: struct.Struct('>iI').unpack_from}
"""``builtin_interfaces/Time`` reader (sec int32, nanosec uint32) by byte order."""
F8: dict[int, np.dtype] = {LITTLE: np.dtype('<f8'), BIG: np.dtype('>f8')}
"""float64 by byte order."""


def byte_order(data: bytes) -> int | None:
    """:data:`LITTLE` or :data:`BIG` from the encapsulation header of ``data``, None if it is
    not plain CDR (too short, or another encapsulation). The walkers make the same check
    inline on their hot path."""
    if len(data) < ORIGIN or data[0] != 0 or data[1] > 1:
        return None
    return data[1]


def align(offset: int, n: int) -> int:
    """``offset`` moved up to the next start of an ``n``-byte primitive (n = 1, 2, 4, 8)."""
    return offset + (-(offset - ORIGIN) % n)


def read_time(data: bytes, offset: int = ORIGIN) -> tuple[int, int] | None:
    """``(sec, nanosec)`` of the ``builtin_interfaces/Time`` at ``offset`` of plain CDR bytes
    (by default the first field: ``header.stamp`` of a message that starts with a
    ``std_msgs/Header``, ``clock`` of a ``rosgraph_msgs/Clock``), None if the bytes are too
    short or of another encapsulation. The values are not range-checked."""
    if len(data) < offset + 8 or data[0] != 0 or data[1] > 1:
        return None
    return TIME[data[1]](data, offset)


def stamp_ns(data: bytes) -> int | None:
    """The first field's time (see :func:`read_time`) as integer ns, sec * 1e9 + nanosec (as
    rclpy's ``Time`` adds them); None if it cannot be read."""
    if len(data) < 12 or data[0] != 0 or data[1] > 1:
        return None
    sec, nanosec = TIME[data[1]](data, ORIGIN)
    return to_ns(sec, nanosec)


def string_bytes(text: str, offset: int) -> tuple[bytes, int]:
    """A little-endian CDR string written at ``offset`` (the padding before its length
    included): its bytes and the offset after it."""
    pad = align(offset, 4) - offset
    raw = text.encode() + b'\x00'
    out = b'\x00' * pad + struct.pack('<I', len(raw)) + raw
    return out, offset + len(out)


def head_spans(spans: list[tuple[int, int]], data: bytes) -> tuple[tuple[int, bytes], ...]:
    """The bytes of ``data`` in ``spans`` ((start, end), in order), adjacent spans joined."""
    merged: list[list[int]] = []
    for start, end in spans:
        if merged and merged[-1][1] == start:
            merged[-1][1] = end
        elif end > start:
            merged.append([start, end])
    return tuple((start, data[start:end]) for start, end in merged)


def value_run(fields: tuple[tuple[int, int], ...]) -> tuple[int, int, tuple[tuple[int, int], ...]]:
    """The float64 sequences ``fields`` ((offset, count) each) as one run of values: (offset,
    count, (start, stop) of each sequence in the run). The values of every non-empty sequence
    start at an offset aligned to 8, so all lie on one grid of 8 bytes from the first; the bytes
    between them (counts, padding) are read as doubles of the run but belong to no sequence."""
    full = [(offset, n) for offset, n in fields if n]
    if not full:
        return ORIGIN, 0, ((0, 0),) * len(fields)
    start = full[0][0]
    stop = max(offset + 8 * n for offset, n in full)
    return start, (stop - start) // 8, tuple(
        ((offset - start) // 8, (offset - start) // 8 + n) if n else (0, 0)
        for offset, n in fields)


class Layout(NamedTuple):
    """Where the fields of one message lie, as a walker found them (one per message type:
    :func:`~fara_common.cdr.joint_state.joint_state_layout`,
    :func:`~fara_common.cdr.multi_array.multi_array_layout`,
    :func:`~fara_common.cdr.clock.clock_layout`).

    Every message of the same ``size`` and byte order whose bytes at the offsets of ``head``
    are those of ``head`` has this layout: ``head`` holds every byte the walker's decisions
    depend on (string lengths and their text, sequence counts, the other integers), i.e. the
    whole message but the encapsulation header, the padding, the stamp and the float64 values.
    """

    size: int
    """Length of the message (bytes)."""
    order: int
    """Byte order, ``data[1]``: :data:`LITTLE` or :data:`BIG`."""
    head: tuple[tuple[int, bytes], ...]
    """(offset, bytes) of the structural bytes (see above)."""
    stamp: int | None
    """Offset of the ``builtin_interfaces/Time`` stamp, or None (no stamp)."""
    names: tuple[str, ...] | None
    """The joint names of a JointState, else None."""
    fields: tuple[tuple[int, int], ...]
    """(offset, count) of each float64 sequence, in declaration order (offset of the values:
    for an empty sequence, where they would start)."""
    end: int
    """Offset after the last field: below ``size`` if the message carries trailing bytes
    (Fast DDS leaves some after a message that ends in an empty sequence)."""
    run: tuple[int, int, tuple[tuple[int, int], ...]]
    """The float64 sequences as one run of values, to read them with one
    :func:`numpy.frombuffer`: (offset, count, (start, stop) of each sequence in the run); see
    :func:`value_run`."""
