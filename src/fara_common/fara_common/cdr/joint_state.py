"""``sensor_msgs/JointState`` read from its CDR bytes, and written.

Layout (plain CDR, :mod:`fara_common.cdr.wire`): ``header.stamp.sec`` int32 and
``header.stamp.nanosec`` uint32 at byte 4, ``header.frame_id`` (string), ``name`` (uint32 count,
then each string), then ``position``, ``velocity``, ``effort``: each a uint32 count, then the
float64 values aligned to 8.

:func:`joint_state_layout` walks a message to that :class:`~fara_common.cdr.wire.Layout`
(remembered per shape: :mod:`fara_common.cdr.cache`); :func:`parse_joint_state` reads the
fields the fara nodes use at its offsets. Bytes the walker does not take give None: truncated,
a string without its NUL, a name that is not UTF-8 or holds a NUL (rclpy would cut it there),
another encapsulation. The nodes then fall back to rclpy
(:func:`fara_common.ros.decode.joint_state_fields`).

:class:`JointStateSerializer` writes messages of fixed names: one at a time as bytes for
``publisher.publish``, or many at once as the rows of an array (bags, derived topics).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from fara_common.cdr.cache import LayoutCache
from fara_common.cdr.rows import as_rows, put_floats, put_times, template
from fara_common.cdr.wire import (
    BIG,
    F8,
    HEADER_LE,
    LITTLE,
    ORIGIN,
    TIME,
    U32,
    Layout,
    align,
    head_spans,
    string_bytes,
    value_run,
)
from fara_common.mathutil import FloatArray, as_floats
from fara_common.units import sec_nanosec, to_ns

FIELDS = ('position', 'velocity', 'effort')
"""The float64 sequences of a JointState, in declaration order (:attr:`Layout.fields`)."""


class JointStateFields(NamedTuple):
    """What the fara nodes read of a JointState."""

    stamp_ns: int
    name: tuple[str, ...]
    position: FloatArray
    velocity: FloatArray
    effort: FloatArray


def _walk(data: bytes) -> Layout | None:
    """The layout of one JointState, field by field (None: not the plain layout)."""
    size = len(data)
    if size < 16 or data[0] != 0 or data[1] > 1:
        return None
    u32 = U32[data[1]]
    try:
        end = ORIGIN + 8
        frame_len = u32(data, end)[0]
        spans = [(end, end + 4 + frame_len)]
        end = align(end + 4 + frame_len, 4)
        count = u32(data, end)[0]
        spans.append((end, end + 4))
        end += 4
        if count > size:  # each name takes at least 5 bytes: not a JointState
            return None
        names = []
        for _ in range(count):
            end = align(end, 4)
            n = u32(data, end)[0]
            start = end + 4
            spans.append((end, start + n))
            end = start + n
            if n == 0 or end > size or data[end - 1] != 0:
                return None
            text = data[start:end - 1]
            if b'\x00' in text:  # rclpy would cut the name at it: leave it to rclpy
                return None
            names.append(text.decode())
        fields = []
        for _ in range(3):
            end = align(end, 4)
            n = u32(data, end)[0]
            spans.append((end, end + 4))
            end += 4
            if n:
                end = align(end, 8)
            if end + 8 * n > size:
                return None
            fields.append((end, n))
            end += 8 * n
    except (struct.error, UnicodeDecodeError):
        return None
    return Layout(size, data[1], head_spans(spans, data), ORIGIN, tuple(names), tuple(fields),
                  end, value_run(tuple(fields)))


_CACHE = LayoutCache(_walk)
_LAYOUTS = _CACHE.layouts
_TIME = (TIME[BIG], TIME[LITTLE])
_F8 = (F8[BIG], F8[LITTLE])


def joint_state_layout(data: bytes) -> Layout | None:
    """Where the fields of the serialized JointState ``data`` lie (``stamp``, ``names``,
    ``fields`` = position, velocity, effort), or None where the bytes are not the plain layout
    of the module docstring. A shape seen before is not walked again."""
    return _CACHE.layout(data)


def parse_joint_state(data: bytes) -> JointStateFields | None:
    """The fields of a serialized JointState (float64 arrays in native byte order, read-only
    views of ``data`` for little-endian bytes), or None where :func:`joint_state_layout` is."""
    # joint_state_layout inlined (a call less: ~5 % of a read; the nodes read every state)
    size = len(data)
    if size < 16 or data[0] != 0:
        return None
    order = data[1]
    startswith = data.startswith
    for lay in _LAYOUTS:
        if lay.size == size and lay.order == order:
            for at, text in lay.head:
                if not startswith(text, at):
                    break
            else:
                break
    else:
        lay = _CACHE.layout(data)
        if lay is None:
            return None
    sec, nsec = _TIME[order](data, ORIGIN)
    offset, count, ((a0, b0), (a1, b1), (a2, b2)) = lay.run
    values = np.frombuffer(data, _F8[order], count, offset)
    if order == BIG:  # the same doubles, in the machine's byte order
        values = values.astype(np.float64)
    return JointStateFields(to_ns(sec, nsec), lay.names, values[a0:b0],
                            values[a1:b1], values[a2:b2])


_HEAD = struct.Struct('<4siI').pack
"""Encapsulation header and ``header.stamp``."""


class JointStateSerializer:
    """Serialized JointStates of fixed ``names`` and ``frame_id``, built from a stamp and three
    float64 arrays without a JointState object (~1.4 us here, bench/cdr_bench.py; a publish of
    the bytes costs ~3 us less than rclpy's conversion of a filled message). Little-endian CDR,
    padding zero (rclpy's own serialization leaves it as it finds it); rclpy and rosbags read
    the bytes back as the same message, and rosbags writes the same bytes."""

    def __init__(self, names: tuple[str, ...] | list[str], frame_id: str = '') -> None:
        self.names = tuple(names)
        self.frame_id = frame_id
        body, offset = string_bytes(frame_id, ORIGIN + 8)
        pad = align(offset, 4) - offset
        body += b'\x00' * pad + struct.pack('<I', len(self.names))
        offset += pad + 4
        for name in self.names:
            text, offset = string_bytes(name, offset)
            body += text
        self._names_bytes, self._end = body, offset
        self._tails: dict[tuple[int, int, int], struct.Struct] = {}

    def _tail(self, sizes: tuple[int, int, int]) -> struct.Struct:
        """The packing of the three sequences (count, padding, values) after the names."""
        fmt, offset = '<', self._end
        for n in sizes:
            pad = align(offset, 4) - offset
            fmt += f'{pad}xI'
            offset += pad + 4
            if n:
                pad = align(offset, 8) - offset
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
        sec, nanosec = sec_nanosec(stamp_ns)
        return (_HEAD(HEADER_LE, sec, nanosec) + self._names_bytes
                + tail.pack(sizes[0], *as_floats(position), sizes[1], *as_floats(velocity),
                            sizes[2], *as_floats(effort)))

    def rows(self, stamp_ns: np.ndarray, position: FloatArray, velocity: FloatArray,
             effort: FloatArray) -> np.ndarray:
        """K messages at once, one per row of a (K, size) uint8 array: stamps (K,) ns and the
        three arrays (K, n_i), each row the bytes :meth:`serialize` gives for its values."""
        stamp = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
        arrays = [as_rows(a, stamp.size) for a in (position, velocity, effort)]
        first = self.serialize(0, *(np.zeros(a.shape[1]) for a in arrays))
        lay = _walk(first)
        assert lay is not None  # our own bytes
        rows = template(first, stamp.size)
        put_times(rows, ORIGIN, stamp)
        for (offset, _), values in zip(lay.fields, arrays, strict=True):
            put_floats(rows, offset, values)
        return rows
