"""fara_common.cdr.reference: rosbags' decoding of one message, the bag reader's reference
deserializer: both byte orders, bytes after the last field tolerated, a reason for the rest."""

from __future__ import annotations

import numpy as np
import pytest

from fara_common import JOINT_NAMES
from fara_common.cdr import JointStateSerializer
from fara_common.cdr.reference import DecodeError, rosbags_message, typestore

JS = 'sensor_msgs/msg/JointState'


def test_a_joint_state_in_both_byte_orders_and_with_trailing_bytes() -> None:
    ts = typestore()
    data = JointStateSerializer(JOINT_NAMES).serialize(
        12_000_000_345, np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0]), np.zeros(0))
    msg = rosbags_message(data, JS)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345)
    assert list(msg.name) == list(JOINT_NAMES) and msg.velocity.tolist() == [4.0, 5.0, 6.0]
    with pytest.raises(Exception, match='size mismatch'):
        ts.deserialize_cdr(data + bytes(8), JS)  # what rosbags' own entry point does
    assert rosbags_message(data + bytes(8), JS).position.tolist() == [1.0, 2.0, 3.0]
    big = bytes(ts.serialize_cdr(msg, JS, little_endian=False))
    assert rosbags_message(big, JS).effort.size == 0
    assert rosbags_message(big, JS).position.tolist() == [1.0, 2.0, 3.0]


@pytest.mark.parametrize(('data', 'reason'), [
    (b'\x00\x07\x00\x00' + bytes(20), 'not CDR'),
    (b'\x00\x01', 'not CDR'),
    (b'\x00\x01\x00\x00' + bytes(8) + b'\xff\xff\x00\x00', 'rosbags cannot deserialize it'),
])
def test_bytes_rosbags_cannot_decode_raise_the_reason(data: bytes, reason: str) -> None:
    with pytest.raises(DecodeError, match=reason):
        rosbags_message(data, JS)
