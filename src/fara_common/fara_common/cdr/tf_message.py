"""``tf2_msgs/TFMessage`` written as CDR bytes, many at once (the recorder's derived /tf).

Layout (plain CDR, :mod:`fara_common.cdr.wire`): ``transforms`` (uint32 count), then each
``geometry_msgs/TransformStamped``: ``header.stamp`` (int32 sec, uint32 nanosec),
``header.frame_id`` and ``child_frame_id`` (strings), ``transform.translation`` x, y, z and
``transform.rotation`` x, y, z, w (seven float64, aligned to 8).
"""

from __future__ import annotations

from collections.abc import Sequence
import struct

import numpy as np

from fara_common.cdr.rows import put_floats, put_times, template
from fara_common.cdr.wire import HEADER_LE, ORIGIN, align, string_bytes
from fara_common.mathutil import FloatArray

VALUES = 7
"""float64 per transform: translation x, y, z (m), rotation quaternion x, y, z, w."""


class TFMessageSerializer:
    """TFMessages of one TransformStamped per ``(frame_id, child_frame_id)`` of ``frames``
    (little-endian CDR, padding zero: what rosbags writes for the same message)."""

    def __init__(self, frames: Sequence[tuple[str, str]]) -> None:
        self.frames = tuple(frames)
        body, offset = HEADER_LE + struct.pack('<I', len(self.frames)), ORIGIN + 4
        self.stamps: list[int] = []
        """Offset of each transform's header.stamp."""
        self.values: list[int] = []
        """Offset of each transform's seven float64."""
        for parent, child in self.frames:
            pad = align(offset, 4) - offset
            body += b'\x00' * (pad + 8)
            self.stamps.append(offset + pad)
            offset += pad + 8
            for text in (parent, child):
                raw, offset = string_bytes(text, offset)
                body += raw
            pad = align(offset, 8) - offset
            body += b'\x00' * (pad + 8 * VALUES)
            self.values.append(offset + pad)
            offset += pad + 8 * VALUES
        self._template = body

    def rows(self, stamp_ns: np.ndarray, values: FloatArray) -> np.ndarray:
        """K messages, one per row of a (K, size) uint8 array: every transform of message k
        stamped ``stamp_ns[k]`` (ns), with ``values[k, e]`` (K, E, 7) for transform e."""
        stamp = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
        values = np.asarray(values, dtype=np.float64).reshape(stamp.size, len(self.frames),
                                                              VALUES)
        rows = template(self._template, stamp.size)
        for e, (at_stamp, at_values) in enumerate(zip(self.stamps, self.values, strict=True)):
            put_times(rows, at_stamp, stamp)
            put_floats(rows, at_values, values[:, e])
        return rows
