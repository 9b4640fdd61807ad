"""fara_common.cdr.multi_array: Float64MultiArray values read from the bytes are rclpy's and
rosbags', bit for bit, in both byte orders; the commands written are what rosbags writes; the
nodes' rclpy fallback (fara_common.ros.decode.command_values) takes the rest."""

from __future__ import annotations

import math
import random
import struct

from cdr_messages import (
    f8,
    fuzzed,
    multi_arrays,
    rclpy_multi_array,
    rosbags_multi_array,
    rosbags_read,
    serialize_rosbags,
)
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from fara_common.cdr import multi_array as ma
from fara_common.cdr.multi_array import CommandSerializer, multi_array_data, multi_array_layout
from fara_common.ros.decode import command_values


@pytest.fixture(autouse=True)
def _no_layouts() -> None:
    ma._CACHE.clear()


def _command(n: int, label: str, values: np.ndarray) -> Float64MultiArray:
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=label, size=n, stride=n)]
    msg.data = values.tolist()
    return msg


@pytest.mark.parametrize('label', ['joints', '', 'ab', 'abc', 'abcd', 'é'])
def test_commands_are_rosbags_bytes_and_read_back_as_the_message(label: str) -> None:
    """CommandSerializer: the JointGroupEffortController layout (one dimension, size = stride
    = n, data_offset 0); rclpy reads it back as that message, rosbags writes the same bytes,
    rclpy's own serialization differs only in padding and bytes after the last field."""
    rng = random.Random(1)
    for n in range(7):
        values = np.array([rng.choice([rng.uniform(-5, 5), math.nan, -0.0, math.inf])
                           for _ in range(n)])
        data = CommandSerializer(n, label).serialize(values)
        want = _command(n, label, values)
        back = deserialize_message(data, Float64MultiArray)
        assert back.layout == want.layout
        assert f8(back.data) == f8(values)
        assert data == serialize_rosbags(rosbags_multi_array(want))
        theirs = serialize_message(want)
        assert multi_array_layout(theirs).end == len(data) <= len(theirs)
        assert all(a == b or b == 0 for a, b in zip(theirs, data, strict=False))
        assert f8(multi_array_data(data)) == f8(values)


def test_a_command_of_another_length_is_refused() -> None:
    with pytest.raises(ValueError, match='3 values'):
        CommandSerializer(3).serialize(np.zeros(2))
    with pytest.raises(ValueError, match='3 values'):
        CommandSerializer(3).rows(np.zeros((4, 2)))


def test_rows_are_the_serialized_commands() -> None:
    values = np.random.default_rng(3).normal(size=(9, 3))
    writer = CommandSerializer(3)
    rows = writer.rows(values)
    assert [r.tobytes() for r in rows] == [writer.serialize(v) for v in values]
    assert CommandSerializer(0).rows(np.zeros((2, 0))).shape == (2, len(writer._head) + 4)


def test_values_of_any_float64_multi_array_equal_rclpys_and_rosbags() -> None:
    """multi_array_data on messages of every layout (0-3 dimensions, labels of 0-5 characters,
    any size, stride and data_offset, 0-7 values with NaN and -0.0) equals rclpy's and rosbags'
    data, bit for bit, little and big endian."""
    for msg in multi_arrays(500):
        data = serialize_message(msg)
        got = multi_array_data(data)
        assert got is not None and f8(got) == f8(msg.data)
        assert f8(got) == f8(rosbags_read(data, 'std_msgs/msg/Float64MultiArray').data)
        big = serialize_rosbags(rosbags_multi_array(msg), little_endian=False)
        assert f8(multi_array_data(big)) == f8(got) == f8(rclpy_multi_array(big))
    assert multi_array_data(b'\x00\x01\x00\x00' + b'\xff' * 12) is None
    assert command_values(b'\x00\x01\x00\x00' + b'\xff' * 12) is None


def test_the_layout_locates_the_data() -> None:
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='joints', size=3, stride=3),
                      MultiArrayDimension(label='xy', size=1, stride=1)]
    msg.layout.data_offset = 2
    msg.data = [1.25, -2.5, 3.75]
    for little in (True, False):
        data = serialize_rosbags(rosbags_multi_array(msg), little)
        lay = multi_array_layout(data)
        (offset, n), = lay.fields
        assert n == 3 and lay.stamp is None and lay.names is None and lay.end == len(data)
        e = '<' if little else '>'
        assert list(struct.unpack_from(f'{e}3d', data, offset)) == list(msg.data)


@pytest.mark.parametrize('little_endian', [True, False])
def test_fuzzed_and_truncated_commands_read_as_rclpy_reads_them_or_not_at_all(
        little_endian: bool) -> None:
    """Random byte changes and cuts never raise: the values are None or rclpy's, bit for bit,
    and the nodes' command_values is rclpy's reading whenever rclpy reads the bytes."""
    rng = random.Random(12)
    bases = [serialize_rosbags(rosbags_multi_array(msg), little_endian)
             for msg in multi_arrays(4, seed=9)]
    taken = 0
    for _ in range(3000):
        data = fuzzed(rng.choice(bases), rng)
        got = multi_array_data(data)
        want = rclpy_multi_array(data)
        if got is not None:
            taken += 1
            assert want is not None and f8(got) == f8(want)
        node = command_values(data)
        assert (node is None) == (want is None)
        if node is not None:
            assert f8(node) == f8(want)
    assert taken > 500


def test_a_cache_hit_gives_what_a_walk_gives() -> None:
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='joints', size=3, stride=3)]
    msg.data = [1.0, 2.0, 3.0]
    data = serialize_rosbags(rosbags_multi_array(msg))
    first = multi_array_layout(data)
    hits = 0
    for i in range(len(data)):
        for value in (0, 1, 0x5A, 0xFF):
            other = bytearray(data)
            other[i] = value
            found = multi_array_layout(bytes(other))
            ma._CACHE.layouts[:] = [first]
            assert found == ma._walk(bytes(other)), (i, value)
            hits += found is first
    assert hits > 3 * 8 * 4  # the values: the remembered layout itself


def test_a_label_without_its_nul_is_left_to_rclpy() -> None:
    """rclpy reads a string whose last byte is not NUL as text (that byte included); the walker
    does not guess at it, and the nodes' reading is rclpy's."""
    data = bytearray(CommandSerializer(3).serialize(np.array([1.0, 2.0, 3.0])))
    nul = bytes(data).index(b'joints') + 6
    data[nul] = ord('x')
    assert multi_array_data(bytes(data)) is None
    assert command_values(bytes(data)) == rclpy_multi_array(bytes(data)) == [1.0, 2.0, 3.0]


def test_the_structural_bytes_of_a_command_are_all_but_header_padding_and_values() -> None:
    """The command of docs/interfaces.md, 60 bytes: dim count 4..8, label length and 'joints'
    NUL 8..19, padding 19, size and stride 20..28, data_offset 28..32, data count 32..36, the
    values 36..60 (aligned to 8 from byte 4: no padding)."""
    data = CommandSerializer(3).serialize(np.array([1.0, 2.0, 3.0]))
    lay = multi_array_layout(data)
    assert len(data) == 60 and lay.fields == ((36, 3),)
    assert lay.head == ((4, data[4:19]), (20, data[20:36]))
