"""``std_msgs/Float64MultiArray`` read from its CDR bytes, and the controller's commands written.

Layout (plain CDR, :mod:`fara_common.cdr.wire`): ``layout.dim`` (uint32 count, then each
``MultiArrayDimension``: ``label`` string, ``size`` and ``stride`` uint32), ``layout.data_offset``
uint32, ``data`` (uint32 count, then the float64 values aligned to 8).

:func:`multi_array_layout` walks a message to its :class:`~fara_common.cdr.wire.Layout`
(remembered per shape, :mod:`fara_common.cdr.cache`; one field: ``data``);
:func:`multi_array_data` reads the values. Bytes the walker does not take (truncated, a label
without its NUL, another encapsulation) give None; the nodes then ask rclpy
(:func:`fara_common.ros.decode.command_values`).

:class:`CommandSerializer` writes the ros2_control ``JointGroupEffortController`` command: one
dimension ``joints`` of size and stride n, data_offset 0, n torques (~1 us instead of rclpy's
~15 us conversion of a message object at each publish).
"""

from __future__ import annotations

import struct

import numpy as np

from fara_common.cdr.cache import LayoutCache
from fara_common.cdr.rows import as_rows, put_floats, template
from fara_common.cdr.wire import (
    HEADER_LE,
    LITTLE,
    ORIGIN,
    U32,
    Layout,
    align,
    head_spans,
    string_bytes,
    value_run,
)
from fara_common.mathutil import FloatArray, as_floats

FIELDS = ('data',)
"""The float64 sequence of a Float64MultiArray (:attr:`Layout.fields`)."""


def _walk(data: bytes) -> Layout | None:
    """The layout of one Float64MultiArray, field by field (None: not the plain layout)."""
    size = len(data)
    if size < 16 or data[0] != 0 or data[1] > 1:
        return None
    u32 = U32[data[1]]
    try:
        end = ORIGIN
        dims = u32(data, end)[0]
        spans = [(end, end + 4)]
        end += 4
        if dims > size:  # each dimension takes at least 13 bytes: not a Float64MultiArray
            return None
        for _ in range(dims):
            end = align(end, 4)
            n = u32(data, end)[0]
            spans.append((end, end + 4 + n))
            end += 4 + n
            if n == 0 or end > size or data[end - 1] != 0:
                return None
            end = align(end, 4)
            spans.append((end, end + 8))  # size, stride
            end += 8
        end = align(end, 4)
        count = u32(data, end + 4)[0]
        spans.append((end, end + 8))  # data_offset, data count
        end += 8
        if count:
            end = align(end, 8)
        if end + 8 * count > size:
            return None
    except struct.error:
        return None
    fields = ((end, count),)
    return Layout(size, data[1], head_spans(spans, data), None, None, fields, end + 8 * count,
                  value_run(fields))


_CACHE = LayoutCache(_walk)


def multi_array_layout(data: bytes) -> Layout | None:
    """Where ``data`` of the serialized Float64MultiArray ``data`` lies, or None where the bytes
    are not the plain layout of the module docstring. A shape seen before is not walked again."""
    return _CACHE.layout(data)


_VALUES: dict[tuple[int, int], struct.Struct] = {}


def multi_array_data(data: bytes) -> list[float] | None:
    """The ``data`` (float64 values) of a serialized Float64MultiArray, or None where
    :func:`multi_array_layout` is."""
    lay = _CACHE.layout(data)
    if lay is None:
        return None
    offset, n = lay.fields[0]
    unpack = _VALUES.get((lay.order, n))
    if unpack is None:
        unpack = _VALUES[lay.order, n] = struct.Struct(
            f'{"<" if lay.order == LITTLE else ">"}{n}d')
    return list(unpack.unpack_from(data, offset))


class CommandSerializer:
    """Float64MultiArray bytes of ``n`` values with the one dimension ``label`` (size and
    stride ``n``, data_offset 0): little-endian CDR, padding zero; rclpy and rosbags read them
    as that message, and rosbags writes the same bytes."""

    def __init__(self, n: int, label: str = 'joints') -> None:
        head, offset = HEADER_LE + struct.pack('<I', 1), ORIGIN + 4
        text, offset = string_bytes(label, offset)
        head += text
        pad = align(offset, 4) - offset
        head += b'\x00' * pad + struct.pack('<III', n, n, 0)
        offset += pad + 12
        self.n = n
        self._head = head
        pad = align(offset + 4, 8) - (offset + 4) if n else 0
        self._tail = struct.Struct(f'<I{pad}x{n}d')

    def serialize(self, values: FloatArray) -> bytes:
        """The message with ``values`` (exactly ``n`` float64 values) as data."""
        if len(values) != self.n:
            raise ValueError(f'a command has {self.n} values, got {len(values)}')
        return self._head + self._tail.pack(self.n, *as_floats(values))

    def rows(self, values: FloatArray) -> np.ndarray:
        """K messages at once, one per row of a (K, size) uint8 array: ``values`` (K, n)."""
        values = as_rows(values, len(values))
        if values.shape[1] != self.n:
            raise ValueError(f'a command has {self.n} values, got {values.shape[1]}')
        first = self.serialize(np.zeros(self.n))
        lay = _walk(first)
        assert lay is not None  # our own bytes
        rows = template(first, values.shape[0])
        put_floats(rows, lay.fields[0][0], values)
        return rows
