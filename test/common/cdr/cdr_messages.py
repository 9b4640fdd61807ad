"""Messages of every shape for the CDR tests: rclpy messages and their rosbags twins, and the
readings of both deserializers to compare with bit for bit."""

from __future__ import annotations

from functools import cache
import math
import random
from typing import Any

import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

FLOAT_FIELDS = ('position', 'velocity', 'effort')


@cache
def typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _value(rng: random.Random) -> float:
    return rng.choice([rng.uniform(-1e3, 1e3), math.nan, -math.inf, math.inf, -0.0, 5e-324])


def joint_states(n: int, seed: int = 3) -> list[JointState]:
    """Messages of every shape: names and frame ids of 0..9 characters (some not ASCII), 0..5
    names, arrays of 0..6 values including NaN, infinities, -0.0 and a subnormal, any stamp."""
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        msg = JointState()
        msg.header.stamp.sec = rng.randint(-2**31, 2**31 - 1)
        msg.header.stamp.nanosec = rng.randint(0, 2**32 - 1)
        msg.header.frame_id = ''.join(rng.choice('abé') for _ in range(rng.randint(0, 7)))
        msg.name = [''.join(rng.choice('jointü_') for _ in range(rng.randint(0, 9)))
                    for _ in range(rng.randint(0, 5))]
        for field in FLOAT_FIELDS:
            setattr(msg, field, [_value(rng) for _ in range(rng.randint(0, 6))])
        out.append(msg)
    return out


def multi_arrays(n: int, seed: int = 4) -> list[Float64MultiArray]:
    """Float64MultiArrays of every layout: 0..3 dimensions, labels of 0..5 characters (some
    not ASCII), any size, stride and data_offset, 0..7 values with NaN and -0.0."""
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(
            label=''.join(rng.choice('jé') for _ in range(rng.randint(0, 5))),
            size=rng.randint(0, 2**32 - 1), stride=rng.randint(0, 9))
            for _ in range(rng.randint(0, 3))]
        msg.layout.data_offset = rng.randint(0, 2**32 - 1)
        msg.data = [_value(rng) for _ in range(rng.randint(0, 7))]
        out.append(msg)
    return out


def rosbags_joint_state(msg: JointState) -> Any:
    """The rosbags twin of an rclpy JointState."""
    t = typestore().types
    stamp = t['builtin_interfaces/msg/Time'](sec=msg.header.stamp.sec,
                                             nanosec=msg.header.stamp.nanosec)
    return t['sensor_msgs/msg/JointState'](
        header=t['std_msgs/msg/Header'](stamp=stamp, frame_id=msg.header.frame_id),
        name=list(msg.name), **{f: np.array(getattr(msg, f), dtype=np.float64)
                                for f in FLOAT_FIELDS})


def rosbags_multi_array(msg: Float64MultiArray) -> Any:
    """The rosbags twin of an rclpy Float64MultiArray."""
    t = typestore().types
    dims = [t['std_msgs/msg/MultiArrayDimension'](label=d.label, size=d.size, stride=d.stride)
            for d in msg.layout.dim]
    return t['std_msgs/msg/Float64MultiArray'](
        layout=t['std_msgs/msg/MultiArrayLayout'](dim=dims, data_offset=msg.layout.data_offset),
        data=np.array(msg.data, dtype=np.float64))


def rosbags_read(data: bytes, msgtype: str) -> Any:
    """rosbags' deserialization of ``data``, any trailing bytes ignored (rclpy's serialization
    of a message ending in an empty sequence carries some, which deserialize_cdr refuses)."""
    ts = typestore()
    msgdef = ts.get_msgdef(msgtype)
    read = msgdef.deserialize_cdr_le if data[1] == 1 else msgdef.deserialize_cdr_be
    return read(memoryview(data)[4:], 0, msgdef.cls, ts)[0]


def serialize_rosbags(msg: Any, little_endian: bool = True) -> bytes:
    return bytes(typestore().serialize_cdr(msg, msg.__msgtype__, little_endian=little_endian))


def f8(values: Any) -> bytes:
    """The doubles of ``values`` as bytes (native float64): what bit-for-bit compares."""
    return np.asarray(values, dtype=np.float64).tobytes()


def rclpy_joint_state(data: bytes) -> tuple[int, tuple[str, ...], list[bytes]] | None:
    """rclpy's reading of JointState bytes: (stamp ns, names, doubles of each array), or None
    where rclpy refuses the bytes."""
    try:
        msg = deserialize_message(data, JointState)
    except Exception:  # noqa: BLE001 - rclpy's error for bytes of no JointState
        return None
    st = msg.header.stamp
    return (st.sec * 10**9 + st.nanosec, tuple(msg.name),
            [f8(getattr(msg, f)) for f in FLOAT_FIELDS])


def rclpy_multi_array(data: bytes) -> list[float] | None:
    """rclpy's ``data`` of Float64MultiArray bytes, or None where rclpy refuses them."""
    try:
        return list(deserialize_message(data, Float64MultiArray).data)
    except Exception:  # noqa: BLE001
        return None


def fuzzed(base: bytes, rng: random.Random) -> bytes:
    """``base`` with 1-4 random bytes changed, then, one time in four, cut at a random length."""
    data = bytearray(base)
    for _ in range(rng.randint(1, 4)):
        data[rng.randrange(len(data))] = rng.randrange(256)
    if rng.random() < 0.25:
        del data[rng.randrange(len(data)):]
    return bytes(data)
