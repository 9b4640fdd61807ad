"""``sensor_msgs/JointState`` read straight from its serialized (CDR) bytes.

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
the caller falls back to rclpy's own deserialization (:func:`joint_state_fields`), which raises
on bytes that are no JointState at all (a guarded callback counts and drops it).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from fara_common.mathutil import FloatArray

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


def parse_joint_state(data: bytes) -> JointStateFields | None:
    """The fields of a serialized JointState, or None where the bytes are not the plain CDR
    layout of the module docstring (then use :func:`joint_state_fields`)."""
    size = len(data)
    if size < 16 or data[0] != 0 or data[1] != 1:
        return None
    u32 = _U32
    sec, nsec = _STAMP(data, _ORIGIN)
    try:
        end = _ORIGIN + 8
        frame_len = u32(data, end)[0]
        end += 4 + frame_len
        end = _align(end, 4)
        count = u32(data, end)[0]
        end += 4
        if count > size:  # each name takes at least 5 bytes: not a JointState
            return None
        names = []
        for _ in range(count):
            end = _align(end, 4)
            n = u32(data, end)[0]
            start = end + 4
            end = start + n
            if n == 0 or end > size or data[end - 1] != 0:
                return None
            names.append(data[start:end - 1].decode())
        arrays = []
        for _ in range(3):
            end = _align(end, 4)
            n = u32(data, end)[0]
            end += 4
            if n:
                end = _align(end, 8)
            if end + 8 * n > size:
                return None
            arrays.append(np.frombuffer(data, _F8, n, end))
            end += 8 * n
    except (struct.error, UnicodeDecodeError):
        return None
    return JointStateFields(sec * 1_000_000_000 + nsec, tuple(names), *arrays)


def joint_state_fields(data: bytes) -> JointStateFields:
    """:func:`parse_joint_state`, else rclpy's deserialization of ``data`` (which raises if
    the bytes are no JointState)."""
    fields = parse_joint_state(data)
    if fields is not None:
        return fields
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    msg = deserialize_message(data, JointState)
    stamp = msg.header.stamp
    return JointStateFields(stamp.sec * 1_000_000_000 + stamp.nanosec, tuple(msg.name),
                            *(np.array(a, dtype=np.float64)
                              for a in (msg.position, msg.velocity, msg.effort)))
