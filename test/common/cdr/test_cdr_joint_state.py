"""fara_common.cdr.joint_state: a JointState read from its CDR bytes is what rclpy and rosbags
read, bit for bit, in both byte orders; what it writes is what rosbags writes; and the rclpy
fallback of the nodes (fara_common.ros.decode.joint_state_fields) takes the rest."""

from __future__ import annotations

import random
import struct

from cdr_messages import (
    FLOAT_FIELDS,
    f8,
    fuzzed,
    joint_states,
    rclpy_joint_state,
    rosbags_joint_state,
    rosbags_read,
    serialize_rosbags,
)
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from fara_common.cdr import joint_state as js
from fara_common.cdr.cache import MAX_HEAD
from fara_common.cdr.joint_state import (
    JointStateSerializer,
    joint_state_layout,
    parse_joint_state,
)
from fara_common.ros import messages as m
from fara_common.ros.decode import joint_state_fields


@pytest.fixture(autouse=True)
def _no_layouts() -> None:
    """Every test starts with an empty layout cache."""
    js._CACHE.clear()


def _reading(fields: js.JointStateFields) -> tuple[int, tuple[str, ...], list[bytes]]:
    for a in (fields.position, fields.velocity, fields.effort):
        assert a.dtype == np.float64 and a.dtype.isnative
    return fields.stamp_ns, fields.name, [f8(a) for a in fields[2:]]


def test_fields_equal_rclpys_and_rosbags_bit_for_bit() -> None:
    for msg in joint_states(500):
        data = serialize_message(msg)
        fields = parse_joint_state(data)
        assert fields is not None
        assert _reading(fields) == rclpy_joint_state(data)
        ref = rosbags_read(data, 'sensor_msgs/msg/JointState')
        assert fields.stamp_ns == ref.header.stamp.sec * 10**9 + ref.header.stamp.nanosec
        assert fields.name == tuple(ref.name)
        assert [f8(a) for a in fields[2:]] == [f8(getattr(ref, f)) for f in FLOAT_FIELDS]


def test_big_endian_messages_read_as_rclpy_reads_them() -> None:
    """CDR big endian (encapsulation 00 00, as rosbags writes it with little_endian=False):
    read by the walker itself, the same values as the little-endian bytes of the message and as
    rclpy's reading of the big-endian bytes."""
    for msg in joint_states(300, seed=8):
        twin = rosbags_joint_state(msg)
        big = serialize_rosbags(twin, little_endian=False)
        assert big[:2] == b'\x00\x00'
        fields = parse_joint_state(big)
        assert fields is not None
        assert _reading(fields) == rclpy_joint_state(big)
        assert _reading(fields) == _reading(parse_joint_state(serialize_rosbags(twin)))


def test_truncated_or_foreign_bytes_are_not_guessed_at() -> None:
    msg = joint_states(1)[0]
    msg.name, msg.position = ['joint1', 'joint2'], [1.0, 2.0]
    data = serialize_message(msg)
    end = joint_state_layout(data).end  # rclpy may leave bytes after the last field
    for cut in range(len(data) + 1):
        assert (parse_joint_state(data[:cut]) is None) == (cut < end)
    for encapsulation in (b'\x00\x02', b'\x00\x03', b'\x00\x07', b'\x01\x01'):  # PL, XCDR2...
        assert parse_joint_state(encapsulation + data[2:]) is None
    assert parse_joint_state(data[:4] + b'\xff' * (len(data) - 4)) is None
    assert joint_state_fields(b'\x00\x01\x00\x00' + b'\xff' * 8) is None  # no JointState


def test_a_name_with_an_embedded_nul_is_left_to_rclpy() -> None:
    """rclpy reads a string only up to its first NUL: such a name is not parsed here, so that
    both paths always agree (found by fuzzing against deserialize_message)."""
    msg = joint_states(1)[0]
    msg.name, msg.position, msg.velocity, msg.effort = ['joint1'], [1.0], [2.0], []
    data = bytearray(serialize_message(msg))
    at = bytes(data).index(b'joint1') + 5
    data[at] = 0  # 'joint' NUL NUL
    assert parse_joint_state(bytes(data)) is None
    assert joint_state_fields(bytes(data)).name == ('joint',)


@pytest.mark.parametrize('little_endian', [True, False])
def test_fuzzed_bytes_parse_as_rclpy_reads_them_or_not_at_all(little_endian: bool) -> None:
    """Bytes changed at random and cut short at random never raise: the reading is None or
    rclpy's, bit for bit; the nodes' reading (joint_state_fields) is rclpy's whenever rclpy
    reads the bytes at all."""
    rng = random.Random(11)
    bases = [serialize_rosbags(rosbags_joint_state(msg), little_endian)
             for msg in joint_states(3)]
    taken = 0
    for _ in range(3000):
        data = fuzzed(rng.choice(bases), rng)
        fields = parse_joint_state(data)
        ref = rclpy_joint_state(data)
        if fields is not None:
            taken += 1
            assert _reading(fields) == ref
        node = joint_state_fields(data)
        assert (node is None) == (ref is None)
        if node is not None:
            assert _reading(node) == ref
    assert taken > 500  # the walker read a good share itself: not a test of the fallback only


def test_a_cache_hit_gives_what_a_walk_gives() -> None:
    """With the layout of a message remembered, every message that differs from it in one byte
    (any byte, any value) gets the layout a fresh walk finds: the cache keys on every byte a
    walk depends on and on nothing a message may change freely (stamp, values, padding)."""
    msg = JointState()
    msg.header.frame_id = 'ab'
    msg.name, msg.position, msg.velocity, msg.effort = ['j1', 'joint_2'], [1.0, 2.0], [], [3.0]
    data = serialize_message(msg)
    first = joint_state_layout(data)
    hits = 0
    for i in range(len(data)):
        for value in (0, 1, 0x5A, 0xFF):
            other = bytearray(data)
            other[i] = value
            other = bytes(other)
            walked = js._walk(other)
            found = joint_state_layout(other)
            js._CACHE.layouts[:] = [first]  # a new walk leaves the cache as it was
            assert found == walked, (i, value)
            hits += found is first
    assert hits > 8 * 4  # stamp, values, padding: the remembered layout itself


def test_a_shape_seen_before_is_read_from_its_own_bytes(monkeypatch: pytest.MonkeyPatch) -> None:
    """Messages of one size and names whose arrays differ in length (position 2 + velocity 1
    against 1 + 2 values: same size, same names) and in values, little and big endian,
    interleaved, so that each is parsed right after another shape was remembered: every one
    equals rclpy's reading, and only the first of each shape is walked field by field."""
    walked = []
    walk = js._CACHE.walk
    monkeypatch.setattr(js._CACHE, 'walk', lambda data: walked.append(data) or walk(data))
    seen = set()
    rng = random.Random(5)
    shapes = [(2, 1, 3), (1, 2, 3), (3, 3, 0), (2, 1, 3)]
    for i in range(400):
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = i, rng.randint(0, 10**9 - 1)
        msg.header.frame_id = 'base' if i % 3 else ''
        msg.name = ['joint1', 'joint2', 'joint3']
        for field, n in zip(FLOAT_FIELDS, shapes[i % 4], strict=True):
            setattr(msg, field, [rng.uniform(-5.0, 5.0) for _ in range(n)])
        little = i < 200  # then big endian: 6 shapes each, all in the cache at once
        seen.add((msg.header.frame_id, shapes[i % 4], little))
        data = serialize_rosbags(rosbags_joint_state(msg), little)
        assert _reading(parse_joint_state(data)) == rclpy_joint_state(data)
    assert len(walked) == len(seen)  # one walk per shape


def test_long_names_are_read_but_their_layout_is_not_kept() -> None:
    """A publisher with names of more than MAX_HEAD bytes in all (hostile or odd) is read
    field by field every time; nothing of it is held."""
    msg = JointState()
    msg.name = ['j' * (MAX_HEAD // 2)] * 3
    msg.position = msg.velocity = msg.effort = [1.0, 2.0, 3.0]
    data = serialize_message(msg)
    for _ in range(2):
        assert parse_joint_state(data).name == tuple(msg.name)
    assert js._CACHE.layouts == []
    msg.name = ['joint1', 'joint2', 'joint3']
    parse_joint_state(serialize_message(msg))
    assert len(js._CACHE.layouts) == 1


def test_trailing_bytes_are_ignored_as_rclpy_ignores_them() -> None:
    """rclpy's serialization of this message carries 4 bytes after its last field, rosbags'
    none: both read as the same message."""
    msg = joint_states(1)[0]
    msg.name, msg.position, msg.velocity, msg.effort = ['a', 'b'], [1.0, 2.0], [3.0, 4.0], []
    data = serialize_rosbags(rosbags_joint_state(msg))
    assert joint_state_layout(data).end == len(data)
    theirs = serialize_message(msg)
    assert len(theirs) == len(data) + 4
    assert joint_state_layout(theirs).end == len(data)
    assert _reading(parse_joint_state(theirs)) == rclpy_joint_state(theirs)
    assert _reading(parse_joint_state(theirs)) == _reading(parse_joint_state(data))


def test_the_layout_locates_every_field() -> None:
    """The offsets of joint_state_layout hold what rosbags wrote there: the stamp at 4, each
    array's values at its offset (distinct values, so a wrong offset cannot match)."""
    msg = JointState()
    msg.header.frame_id = 'base_link'
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 9
    msg.name = ['joint3', 'gripper', 'joint1', 'joint2']
    msg.position = [3.0, 9.0, 1.0, 2.0]
    msg.velocity = [-1.5, -2.5, -3.5, -4.5]
    msg.effort = []
    for little in (True, False):
        data = serialize_rosbags(rosbags_joint_state(msg), little)
        lay = joint_state_layout(data)
        e = '<' if little else '>'
        assert lay.order == (1 if little else 0)
        assert lay.stamp == 4 and struct.unpack_from(f'{e}iI', data, 4) == (7, 9)
        assert lay.names == tuple(msg.name)
        assert [n for _, n in lay.fields] == [4, 4, 0]
        for (offset, n), want in zip(lay.fields[:2], (msg.position, msg.velocity), strict=True):
            assert list(struct.unpack_from(f'{e}{n}d', data, offset)) == list(want)
        assert lay.end == len(data)


def test_the_structural_bytes_of_a_state_are_all_but_header_stamp_padding_and_values() -> None:
    """A JointState of joint1..3 and frame id 'ab', 156 bytes: stamp 4..12, frame id length
    and 'ab' NUL 12..19, padding 19, name count and joint1 20..35 (length, 6 characters and
    NUL), padding 35, joint2 36..47, padding 47, joint3 48..59, padding 59, position count
    60..64, padding 64..68 (values align to 8 from byte 4), values 68..92, velocity count
    92..96, padding, values 100..124, effort count 124..128, padding, values 132..156."""
    data = JointStateSerializer(('joint1', 'joint2', 'joint3'), 'ab').serialize(
        0, np.zeros(3), np.zeros(3), np.zeros(3))
    lay = joint_state_layout(data)
    assert len(data) == 156 and lay.fields == ((68, 3), (100, 3), (132, 3))
    assert lay.head == tuple((start, data[start:end]) for start, end in (
        (12, 19), (20, 35), (36, 47), (48, 59), (60, 64), (92, 96), (124, 128)))


def test_serialized_bytes_are_rosbags_and_read_back_by_rclpy() -> None:
    """JointStateSerializer: rclpy reads its bytes back as the message it was given, rosbags
    writes exactly the same bytes, and rclpy's own serialization differs only in the padding
    (which it leaves as it finds it) and in the bytes it may leave after the last field (up to 8
    here, as uninitialised as the padding)."""
    rng = random.Random(5)
    for msg in joint_states(500):
        names = list(msg.name)
        writer = JointStateSerializer(names, msg.header.frame_id)
        arrays = [np.array(getattr(msg, f), dtype=np.float64) for f in FLOAT_FIELDS]
        ns = rng.randint(-10**12, 2**31 * 10**9 - 1)
        m.set_stamp(msg.header.stamp, ns)
        data = writer.serialize(ns, *arrays)
        back = deserialize_message(data, JointState)
        assert back.header == msg.header
        assert back.name == names
        assert [f8(getattr(back, f)) for f in FLOAT_FIELDS] == [f8(a) for a in arrays]
        assert data == serialize_rosbags(rosbags_joint_state(msg))
        theirs = serialize_message(msg)
        assert joint_state_layout(theirs).end == len(data) <= len(theirs)
        assert all(a == b or b == 0 for a, b in zip(theirs, data, strict=False))
        assert _reading(parse_joint_state(data)) == (ns, tuple(names), [f8(a) for a in arrays])


@pytest.mark.parametrize('sizes', [(3, 3, 3), (3, 0, 2), (0, 0, 0), (1, 4, 0)])
def test_rows_are_the_serialized_messages(sizes: tuple[int, int, int]) -> None:
    rng = np.random.default_rng(2)
    k = 7
    stamps = rng.integers(0, 2**31 * 10**9, k)
    arrays = [rng.normal(size=(k, n)) for n in sizes]
    arrays[0][:, :1] = np.nan if sizes[0] else arrays[0][:, :1]
    writer = JointStateSerializer(('joint1', 'jé', ''), 'base')
    rows = writer.rows(stamps, *arrays)
    assert rows.dtype == np.uint8 and rows.shape[0] == k
    for i in range(k):
        assert rows[i].tobytes() == writer.serialize(int(stamps[i]), *(a[i] for a in arrays))
