"""fara_common.cdr.clock: /clock bytes written are rclpy's and rosbags' serialization of the
message; read back, in both byte orders."""

from __future__ import annotations

from cdr_messages import serialize_rosbags, typestore
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock

from fara_common.cdr.clock import clock_bytes, clock_layout, clock_rows, clock_time
from fara_common.ros import messages as m

STAMPS = [0, 1, 999_999_999, 10**9, 12_345_678_901_234, (2**31 - 1) * 10**9 + 999_999_999,
          -1, -2**31 * 10**9]


@pytest.mark.parametrize('ns', STAMPS)
def test_clock_bytes_are_the_clock_message(ns: int) -> None:
    msg = Clock()
    m.set_stamp(msg.clock, ns)
    data = clock_bytes(ns)
    assert deserialize_message(data, Clock) == msg
    assert serialize_message(msg) == data
    t = typestore().types
    twin = t['rosgraph_msgs/msg/Clock'](clock=t['builtin_interfaces/msg/Time'](
        sec=msg.clock.sec, nanosec=msg.clock.nanosec))
    assert serialize_rosbags(twin) == data
    assert clock_time(data) == (msg.clock.sec, msg.clock.nanosec)
    assert clock_time(serialize_rosbags(twin, little_endian=False)) == clock_time(data)


def test_the_layout_and_what_is_not_a_clock() -> None:
    data = clock_bytes(5)
    lay = clock_layout(data)
    assert (lay.stamp, lay.fields, lay.end, lay.order) == (4, (), 12, 1)
    assert clock_layout(data + b'\x00' * 4).end == 12  # trailing bytes
    for bad in (data[:11], b'\x00\x07' + data[2:], b'\x01\x01' + data[2:], b''):
        assert clock_layout(bad) is None and clock_time(bad) is None


def test_rows_are_the_clock_messages() -> None:
    stamps = np.array(STAMPS, dtype=np.int64)
    assert [r.tobytes() for r in clock_rows(stamps)] == [clock_bytes(int(s)) for s in stamps]
