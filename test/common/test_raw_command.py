"""fara_common.ros.raw_command and raw_clock.clock_bytes: messages written as CDR bytes are what
rclpy reads as the same message (and what it writes, padding aside); command values read from
the bytes are rclpy's."""

from __future__ import annotations

import math
import random
import struct

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from fara_common.ros import messages as m
from fara_common.ros.raw_clock import clock_bytes
from fara_common.ros.raw_command import CommandSerializer, command_values


@pytest.mark.parametrize('label', ['joints', '', 'ab', 'abc', 'abcd', 'é'])
def test_commands_read_back_as_the_message(label: str) -> None:
    rng = random.Random(1)
    for n in range(7):
        values = np.array([rng.choice([rng.uniform(-5, 5), math.nan, -0.0, math.inf])
                           for _ in range(n)])
        data = CommandSerializer(n, label).serialize(values)
        want = Float64MultiArray()
        want.layout.dim = [MultiArrayDimension(label=label, size=n, stride=n)]
        want.data = values.tolist()
        back = deserialize_message(data, Float64MultiArray)
        assert back.layout == want.layout
        assert np.array(back.data, dtype=np.float64).tobytes() == values.tobytes()
        theirs = serialize_message(want)
        assert len(theirs) >= len(data)
        assert all(a == b or b == 0 for a, b in zip(theirs, data, strict=False))


def test_a_command_of_another_length_is_refused() -> None:
    with pytest.raises(ValueError, match='3 values'):
        CommandSerializer(3).serialize(np.zeros(2))


@pytest.mark.parametrize('ns', [0, 1, 999_999_999, 10**9, 12_345_678_901_234])
def test_clock_bytes_are_the_clock_message(ns: int) -> None:
    msg = Clock()
    m.set_stamp(msg.clock, ns)
    assert deserialize_message(clock_bytes(ns), Clock) == msg
    assert serialize_message(msg) == clock_bytes(ns)


def test_values_read_from_any_float64_multi_array_equal_rclpys() -> None:
    """command_values on messages of every layout (0-3 dimensions, labels of 0-5 characters,
    any data_offset, 0-7 values with NaN and -0.0) equals rclpy's data, bit for bit; bytes of
    no Float64MultiArray give None."""
    rng = random.Random(4)
    for _ in range(500):
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(
            label=''.join(rng.choice('jé') for _ in range(rng.randint(0, 5))),
            size=rng.randint(0, 9), stride=rng.randint(0, 9)) for _ in range(rng.randint(0, 3))]
        msg.layout.data_offset = rng.randint(0, 4)
        msg.data = [rng.choice([rng.uniform(-9, 9), math.nan, -0.0])
                    for _ in range(rng.randint(0, 7))]
        data = serialize_message(msg)
        got = command_values(data)
        assert got is not None
        assert np.array(got, dtype=np.float64).tobytes() == np.array(
            msg.data, dtype=np.float64).tobytes()
        for cut in (0, 7, len(data) // 2):
            short = command_values(data[:cut])  # the fast path refuses; rclpy decides
            try:
                want = list(deserialize_message(data[:cut], Float64MultiArray).data)
            except Exception:  # noqa: BLE001 - rclpy's error for bytes of no message
                want = None
            if want is None:
                assert short is None
            else:
                assert short is not None and np.array(short).tobytes() == np.array(
                    want, dtype=np.float64).tobytes()
    assert command_values(b'\x00\x01\x00\x00' + b'\xff' * 12) is None


def test_big_endian_values_go_through_rclpy() -> None:
    be = struct.Struct('>I').pack
    data = (b'\x00\x00\x00\x00' + be(0) + be(0)  # no dimension, data_offset 0
            + be(2) + b'\x00' * 4 + struct.pack('>dd', 1.5, -2.0))  # values aligned to 8
    assert command_values(data) == [1.5, -2.0]
