"""``sensor_msgs/JointState`` read straight from its serialized (CDR) bytes, and written.

rclpy turns each received JointState into Python objects (a ``JointState``, its ``Header``,
a ``Time``, four sequences): ~25 us a message here, the largest single cost of a lockstep step
after the control law itself. The observer and controller subscribe raw instead and read the
few fields they use from the bytes with :func:`parse_joint_state` (a few us). The values are
the same: a double is its eight bytes either way, a name the same UTF-8 text.

CDR (XCDR1, as rmw_fastrtps writes it): a 4-byte encapsulation header (``00 01``: little
endian), then, aligned relative to the byte after it,
``header.stamp.sec`` int32, ``header.stamp.nanosec`` uint32, ``header.frame_id`` (uint32 length
counting the NUL, the bytes, NUL), ``name`` (uint32 count, then each string as above, each
length aligned to 4), and ``position``, ``velocity``, ``effort`` (uint32 count aligned to 4,
then the float64 values aligned to 8).

Anything else (truncated bytes, a string without its NUL, text that is not UTF-8, another
encapsulation such as big endian) is not guessed at: :func:`parse_joint_state` returns None and
the caller falls back to rclpy's own deserialization (:func:`joint_state_fields`), which gives
None for bytes that are no JointState at all (the nodes drop those as ``malformed``, counted
per reason and shown in /diagnostics like every other dropped message).

:class:`JointStateSerializer` writes that layout for the nodes' own JointStates (fixed names),
which they publish as bytes.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from fara_common.mathutil import FloatArray, as_floats

_U32 = struct.Struct('<I').unpack_from
_STAMP = struct.Struct('<iI').unpack_from
_F8 = np.dtype('<f8')
_ORIGIN = 4
"""Payload start: CDR alignment counts from the byte after the encapsulation header."""


class JointStateFields(NamedTuple):
    """What the fara nodes read of a JointState."""

    stamp_ns: int
    name: tuple[str, ...]
    position: FloatArray
    velocity: FloatArray
    effort: FloatArray


def _align(offset: int, n: int) -> int:
    return offset + (-(offset - _ORIGIN) % n)


class _Layout(NamedTuple):
    """Where the fields of one shape of message lie: every message of the same ``size`` that
    holds the bytes of ``head`` at their offsets (frame_id and names: lengths and text, not
    the alignment padding, which a writer may leave as it finds it) and whose three counts at
    ``counts[i][0]`` are ``counts[i][1]`` has its arrays at ``counts[i][2]``."""

    size: int
    head: tuple[tuple[int, bytes], ...]
    names: tuple[str, ...]
    counts: tuple[tuple[int, int, int], ...]


_LAYOUTS: list[_Layout] = []
"""The layouts of the last few distinct shapes parsed, newest first (a node sees one or two);
shared by every subscription of the process (a hit reads exactly what a walk would)."""
_MAX_LAYOUTS = 8
_MAX_HEAD = 4096
"""Bytes of frame_id and names beyond which a layout is not remembered (a hostile publisher's
long names are walked every time instead of held)."""


def parse_joint_state(data: bytes) -> JointStateFields | None:
    """The fields of a serialized JointState, or None where the bytes are not the plain CDR
    layout of the module docstring (then use :func:`joint_state_fields`).

    A message of a shape seen before (same size, frame_id, names and array lengths: every
    message of a given publisher) is read at the offsets found the first time, without
    walking the names again; its stamp and values are read from its own bytes as always."""
    size = len(data)
    if size < 16 or data[0] != 0 or data[1] != 1:
        return None
    u32 = _U32
    startswith = data.startswith
    for lay in _LAYOUTS:
        if lay.size != size:
            continue
        for at, text in lay.head:
            if not startswith(text, at):
                break
        else:
            c0, c1, c2 = lay.counts
            if (u32(data, c0[0])[0] == c0[1] and u32(data, c1[0])[0] == c1[1]
                    and u32(data, c2[0])[0] == c2[1]):
                sec, nsec = _STAMP(data, _ORIGIN)
                return JointStateFields(
                    sec * 1_000_000_000 + nsec, lay.names,
                    np.frombuffer(data, _F8, c0[1], c0[2]),
                    np.frombuffer(data, _F8, c1[1], c1[2]),
                    np.frombuffer(data, _F8, c2[1], c2[2]))
    return _parse_walk(data, size)


def _parse_walk(data: bytes, size: int) -> JointStateFields | None:
    """:func:`parse_joint_state` field by field; remembers the layout of what it parsed."""
    u32 = _U32
    sec, nsec = _STAMP(data, _ORIGIN)
    try:
        end = _ORIGIN + 8
        frame_len = u32(data, end)[0]
        spans = [(end, end + 4 + frame_len)]  # what the head holds: no padding
        end += 4 + frame_len
        end = _align(end, 4)
        count = u32(data, end)[0]
        spans.append((end, end + 4))
        end += 4
        if count > size:  # each name takes at least 5 bytes: not a JointState
            return None
        names = []
        for _ in range(count):
            end = _align(end, 4)
            n = u32(data, end)[0]
            start = end + 4
            spans.append((end, start + n))
            end = start + n
            if n == 0 or end > size or data[end - 1] != 0:
                return None
            text = data[start:end - 1]
            if b'\x00' in text:  # rclpy would cut the name at it: let rclpy read this one
                return None
            names.append(text.decode())
        arrays, counts = [], []
        for _ in range(3):
            end = _align(end, 4)
            at = end
            n = u32(data, end)[0]
            end += 4
            if n:
                end = _align(end, 8)
            if end + 8 * n > size:
                return None
            arrays.append(np.frombuffer(data, _F8, n, end))
            counts.append((at, n, end))
            end += 8 * n
    except (struct.error, UnicodeDecodeError):
        return None
    fields = JointStateFields(sec * 1_000_000_000 + nsec, tuple(names), *arrays)
    if spans[-1][1] - spans[0][0] <= _MAX_HEAD:
        _LAYOUTS.insert(0, _Layout(size, _head(data, spans), fields.name, tuple(counts)))
        del _LAYOUTS[_MAX_LAYOUTS:]
    return fields


def _head(data: bytes, spans: list[tuple[int, int]]) -> tuple[tuple[int, bytes], ...]:
    """The bytes of ``spans`` (start, end) of ``data``, adjacent spans joined."""
    merged: list[list[int]] = []
    for start, end in spans:
        if merged and merged[-1][1] == start:
            merged[-1][1] = end
        else:
            merged.append([start, end])
    return tuple((start, data[start:end]) for start, end in merged)


def joint_state_fields(data: bytes) -> JointStateFields | None:
    """:func:`parse_joint_state`, else rclpy's deserialization of ``data``; None if the bytes
    are no JointState at all (the caller drops the message as ``malformed``, counted)."""
    fields = parse_joint_state(data)
    if fields is not None:
        return fields
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    try:
        msg = deserialize_message(data, JointState)
    except Exception:  # noqa: BLE001 - rclpy's error for bytes of another type
        return None
    stamp = msg.header.stamp
    return JointStateFields(stamp.sec * 1_000_000_000 + stamp.nanosec, tuple(msg.name),
                            *(np.array(a, dtype=np.float64)
                              for a in (msg.position, msg.velocity, msg.effort)))


def _cdr_string(text: str, offset: int) -> tuple[bytes, int]:
    """A CDR string at ``offset`` (its length aligned to 4 first): the bytes, the next offset."""
    pad = -(offset - _ORIGIN) % 4
    raw = text.encode() + b'\x00'
    out = b'\x00' * pad + struct.pack('<I', len(raw)) + raw
    return out, offset + len(out)


_HEAD = struct.Struct('<BBBBiI').pack
"""Encapsulation header (CDR little endian, options 0) and ``header.stamp``."""


class JointStateSerializer:
    """Serialized JointStates of fixed ``names`` and ``frame_id``, built from a stamp and three
    float64 arrays without a JointState object (~2 us; a publish of the bytes costs ~3 us less
    than rclpy's conversion of a filled message). The bytes are those of the layout above, the
    padding zero (rclpy leaves it as it finds it); rclpy reads them back as the same message."""

    def __init__(self, names: tuple[str, ...] | list[str], frame_id: str = '') -> None:
        self.names = tuple(names)
        body, offset = _cdr_string(frame_id, _ORIGIN + 8)
        pad = -(offset - _ORIGIN) % 4
        body += b'\x00' * pad + struct.pack('<I', len(self.names))
        offset += pad + 4
        for name in self.names:
            text, offset = _cdr_string(name, offset)
            body += text
        self._names_bytes, self._end = body, offset
        self._tails: dict[tuple[int, int, int], struct.Struct] = {}

    def _tail(self, sizes: tuple[int, int, int]) -> struct.Struct:
        """The packing of the three sequences (count, padding, values) after the names."""
        fmt, offset = '<', self._end
        for n in sizes:
            pad = -(offset - _ORIGIN) % 4
            fmt += f'{pad}xI'
            offset += pad + 4
            if n:
                pad = -(offset - _ORIGIN) % 8
                fmt += f'{pad}x{n}d'
                offset += pad + 8 * n
        return struct.Struct(fmt)

    def serialize(self, stamp_ns: int, position: FloatArray, velocity: FloatArray,
                  effort: FloatArray) -> bytes:
        """The message stamped ``stamp_ns`` (sec, nanosec = divmod(ns, 1e9), as
        :func:`~fara_common.ros.messages.set_stamp`) with the three arrays (float64 values)."""
        sizes = (len(position), len(velocity), len(effort))
        tail = self._tails.get(sizes)
        if tail is None:
            tail = self._tails[sizes] = self._tail(sizes)
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        return (_HEAD(0x00, 0x01, 0, 0, sec, nanosec) + self._names_bytes
                + tail.pack(sizes[0], *as_floats(position), sizes[1], *as_floats(velocity),
                            sizes[2], *as_floats(effort)))

