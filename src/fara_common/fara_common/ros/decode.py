"""What a node reads of a received message's bytes: :mod:`fara_common.cdr`'s reading, else
rclpy's deserialization.

The CDR readers take plain CDR only and return None for anything else (another
encapsulation, a name with a NUL inside, which rclpy cuts there, truncated bytes); rclpy then
decides, and None from here means the bytes are no such message at all (the nodes drop it as
``malformed``, counted per reason and shown in /diagnostics like every other dropped message).
"""

from __future__ import annotations

import numpy as np

from fara_common.cdr import JointStateFields, multi_array_data, parse_joint_state
from fara_common.units import to_ns


def joint_state_fields(data: bytes) -> JointStateFields | None:
    """The fields of the serialized JointState ``data``
    (:func:`~fara_common.cdr.parse_joint_state`, else rclpy's deserialization); None if the
    bytes are no JointState at all."""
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
    return JointStateFields(to_ns(stamp.sec, stamp.nanosec), tuple(msg.name),
                            *(np.array(a, dtype=np.float64)
                              for a in (msg.position, msg.velocity, msg.effort)))


def command_values(data: bytes) -> list[float] | None:
    """The ``data`` (float64 values) of a serialized Float64MultiArray
    (:func:`~fara_common.cdr.multi_array_data`, else rclpy's deserialization); None if the
    bytes are no Float64MultiArray at all."""
    values = multi_array_data(data)
    if values is not None:
        return values
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64MultiArray

    try:
        return list(deserialize_message(data, Float64MultiArray).data)
    except Exception:  # noqa: BLE001 - rclpy's error for bytes of another type
        return None
