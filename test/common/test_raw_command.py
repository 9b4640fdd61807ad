"""fara_common.ros.raw_command and raw_clock.clock_bytes: messages written as CDR bytes are what
rclpy reads as the same message (and what it writes, padding aside)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from fara_common.ros import messages as m
from fara_common.ros.raw_clock import clock_bytes
from fara_common.ros.raw_command import CommandSerializer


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
