"""The controller's ``std_msgs/Float64MultiArray`` commands written as CDR bytes, and read.

A command (ros2_control ``JointGroupEffortController`` layout: one dimension ``joints`` of size
and stride n, data_offset 0, n torques) is converted by rclpy at each publish from a message
object with a nested ``MultiArrayDimension``: ~15 us here. :class:`CommandSerializer` packs the
same message from the n torques (~1 us); ``publisher.publish(bytes)`` sends them as they are,
and every subscriber reads them as that message.

CDR (XCDR1, little endian, as :mod:`fara_common.ros.raw_joint_state`): encapsulation header,
``layout.dim`` (uint32 count, then each dimension: label as uint32 length counting the NUL,
the bytes, NUL; ``size`` and ``stride`` uint32, aligned to 4), ``layout.data_offset`` uint32,
``data`` (uint32 count, then the float64 values aligned to 8), alignment counted from the byte
after the encapsulation header; padding is zero.

:func:`command_values` reads the data of any Float64MultiArray from its bytes (the plant and
the observer subscribe the commands raw: rclpy's conversion of a received message with its
layout costs ~5 us more); another encapsulation goes through rclpy's deserialization.
"""

from __future__ import annotations

import struct

from fara_common.mathutil import FloatArray, as_floats


class CommandSerializer:
    """Float64MultiArray bytes of ``n`` values with the one dimension ``label`` (size and
    stride ``n``, data_offset 0)."""

    def __init__(self, n: int, label: str = 'joints') -> None:
        text = label.encode() + b'\x00'
        head = b'\x00\x01\x00\x00' + struct.pack('<II', 1, len(text)) + text
        offset = 8 + len(text)  # payload bytes so far (after the encapsulation header)
        pad = -offset % 4
        head += b'\x00' * pad + struct.pack('<III', n, n, 0)
        offset += pad + 12
        self.n = n
        self._head = head
        pad = -(offset + 4) % 8 if n else 0
        self._tail = struct.Struct(f'<I{pad}x{n}d')

    def serialize(self, values: FloatArray) -> bytes:
        """The message with ``values`` (exactly ``n`` float64 values) as data."""
        if len(values) != self.n:
            raise ValueError(f'a command has {self.n} values, got {len(values)}')
        return self._head + self._tail.pack(self.n, *as_floats(values))


_U32 = struct.Struct('<I').unpack_from


def _parse_data(data: bytes) -> list[float] | None:
    """``data`` of a Float64MultiArray in the little-endian layout above, else None."""
    size = len(data)
    if size < 16 or data[0] != 0 or data[1] != 1:
        return None
    try:
        end = 4
        dims = _U32(data, end)[0]
        end += 4
        if dims > size:
            return None
        for _ in range(dims):
            end += -(end - 4) % 4
            n = _U32(data, end)[0]
            end += 4 + n
            if n == 0 or end > size or data[end - 1] != 0:
                return None
            end += -(end - 4) % 4 + 8  # size, stride
        end += -(end - 4) % 4 + 4  # data_offset
        count = _U32(data, end)[0]
        end += 4
        if count:
            end += -(end - 4) % 8
        if end + 8 * count > size:
            return None
        return list(struct.unpack_from(f'<{count}d', data, end))
    except struct.error:
        return None


def command_values(data: bytes) -> list[float] | None:
    """The ``data`` (float64 values) of a serialized Float64MultiArray: read from the bytes
    where they have the layout above, else through rclpy's deserialization; None if the bytes
    are no Float64MultiArray at all."""
    values = _parse_data(data)
    if values is not None:
        return values
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    try:
        return list(deserialize_message(data, Float64MultiArray).data)
    except Exception:  # noqa: BLE001 - rclpy's error for bytes of another type
        return None
