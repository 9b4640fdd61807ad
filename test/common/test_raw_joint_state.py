"""fara_common.ros.raw_joint_state: a JointState read from (written to) its CDR bytes equals
rclpy's."""

from __future__ import annotations

import math
import random
import struct

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from fara_common.ros import messages as m
from fara_common.ros import raw_joint_state
from fara_common.ros.messages import raw_stamp_ns
from fara_common.ros.raw_joint_state import (
    JointStateSerializer,
    joint_state_fields,
    parse_joint_state,
)


def _messages(n: int) -> list[JointState]:
    """Messages of every shape: names and frame ids of 0..9 characters (some not ASCII),
    arrays of 0..6 values including NaN, infinities and -0.0, any stamp."""
    rng = random.Random(3)
    out = []
    for _ in range(n):
        msg = JointState()
        msg.header.stamp.sec = rng.randint(-2**31, 2**31 - 1)
        msg.header.stamp.nanosec = rng.randint(0, 2**32 - 1)
        msg.header.frame_id = ''.join(rng.choice('abé') for _ in range(rng.randint(0, 7)))
        msg.name = [''.join(rng.choice('jointü_') for _ in range(rng.randint(0, 9)))
                    for _ in range(rng.randint(0, 5))]
        for field in ('position', 'velocity', 'effort'):
            setattr(msg, field, [rng.choice([rng.uniform(-1e3, 1e3), math.nan, -math.inf, -0.0])
                                 for _ in range(rng.randint(0, 6))])
        out.append(msg)
    return out


def test_fields_equal_rclpys_bit_for_bit() -> None:
    for msg in _messages(500):
        data = serialize_message(msg)
        fields = parse_joint_state(data)
        assert fields is not None
        ref = deserialize_message(data, JointState)
        assert fields.stamp_ns == ref.header.stamp.sec * 10**9 + ref.header.stamp.nanosec
        assert fields.stamp_ns == raw_stamp_ns(data)
        assert fields.name == tuple(ref.name)
        for got, want in zip(fields[2:], (ref.position, ref.velocity, ref.effort), strict=True):
            assert got.dtype == np.float64
            assert got.tobytes() == np.array(want, dtype=np.float64).tobytes()


def test_truncated_or_foreign_bytes_are_not_guessed_at() -> None:
    msg = _messages(1)[0]
    msg.name, msg.position = ['joint1', 'joint2'], [1.0, 2.0]
    data = serialize_message(msg)
    for cut in range(len(data)):
        assert parse_joint_state(data[:cut]) is None
    big_endian = b'\x00\x00' + data[2:]
    assert parse_joint_state(big_endian) is None
    assert parse_joint_state(data[:4] + b'\xff' * (len(data) - 4)) is None
    assert joint_state_fields(b'\x00\x01\x00\x00' + b'\xff' * 8) is None  # no JointState


def test_a_name_with_an_embedded_nul_is_left_to_rclpy() -> None:
    """rclpy reads a string only up to its first NUL: such a name is not parsed here, so that
    both paths always agree (found by fuzzing against deserialize_message)."""
    msg = _messages(1)[0]
    msg.name, msg.position, msg.velocity, msg.effort = ['joint1'], [1.0], [2.0], []
    data = bytearray(serialize_message(msg))
    at = bytes(data).index(b'joint1') + 5
    data[at] = 0  # 'joint' NUL NUL
    assert parse_joint_state(bytes(data)) is None
    assert joint_state_fields(bytes(data)).name == ('joint',)


def test_fuzzed_bytes_parse_as_rclpy_reads_them_or_not_at_all() -> None:
    rng = random.Random(11)
    base = serialize_message(_messages(3)[2])
    for _ in range(3000):
        data = bytearray(base)
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        fields = parse_joint_state(bytes(data))
        if fields is None:
            continue
        ref = deserialize_message(bytes(data), JointState)
        assert fields.name == tuple(ref.name)
        assert fields.stamp_ns == ref.header.stamp.sec * 10**9 + ref.header.stamp.nanosec
        for got, want in zip(fields[2:], (ref.position, ref.velocity, ref.effort), strict=True):
            assert got.tobytes() == np.array(want, dtype=np.float64).tobytes()


def test_a_shape_seen_before_is_read_from_its_own_bytes(monkeypatch) -> None:
    """Messages of one size and names whose arrays differ in length (position 2 + velocity 1
    against 1 + 2 values: same size, same names) and in values, interleaved, so that each is
    parsed right after another shape was remembered: every one equals rclpy's reading, and
    only the first of each shape is walked field by field."""
    walked = []
    walk = raw_joint_state._parse_walk
    monkeypatch.setattr(raw_joint_state, '_parse_walk',
                        lambda data, size: walked.append(data) or walk(data, size))
    monkeypatch.setattr(raw_joint_state, '_LAYOUTS', [])
    seen = set()
    rng = random.Random(5)
    shapes = [(2, 1, 3), (1, 2, 3), (3, 3, 0), (2, 1, 3)]
    for i in range(400):
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = i, rng.randint(0, 10**9 - 1)
        msg.header.frame_id = 'base' if i % 3 else ''
        msg.name = ['joint1', 'joint2', 'joint3']
        for field, n in zip(('position', 'velocity', 'effort'), shapes[i % 4], strict=True):
            setattr(msg, field, [rng.uniform(-5.0, 5.0) for _ in range(n)])
        seen.add((msg.header.frame_id, shapes[i % 4]))
        data = serialize_message(msg)
        fields = parse_joint_state(data)
        ref = deserialize_message(data, JointState)
        assert fields.stamp_ns == i * 10**9 + ref.header.stamp.nanosec
        assert fields.name == tuple(ref.name)
        for got, want in zip(fields[2:], (ref.position, ref.velocity, ref.effort), strict=True):
            assert got.tobytes() == np.array(want, dtype=np.float64).tobytes()
    assert len(walked) == len(seen)  # one walk per shape


def test_long_names_are_read_but_their_layout_is_not_kept(monkeypatch) -> None:
    """A publisher with names of more than _MAX_HEAD bytes in all (hostile or odd) is read
    field by field every time; nothing of it is held."""
    monkeypatch.setattr(raw_joint_state, '_LAYOUTS', [])
    msg = JointState()
    msg.name = ['j' * (raw_joint_state._MAX_HEAD // 2)] * 3
    msg.position = msg.velocity = msg.effort = [1.0, 2.0, 3.0]
    data = serialize_message(msg)
    for _ in range(2):
        assert parse_joint_state(data).name == tuple(msg.name)
    assert raw_joint_state._LAYOUTS == []
    msg.name = ['joint1', 'joint2', 'joint3']
    parse_joint_state(serialize_message(msg))
    assert len(raw_joint_state._LAYOUTS) == 1


def test_a_big_endian_message_falls_back_to_rclpy() -> None:
    """CDR big endian (what no node here writes, but a valid JointState): parse_joint_state
    leaves it alone, joint_state_fields reads it through rclpy."""
    be = struct.Struct('>I').pack
    data = (b'\x00\x00\x00\x00' + struct.pack('>iI', 7, 9) + be(1) + b'\x00\x00\x00\x00'
            + be(1) + be(2) + b'a\x00\x00\x00'    # name ['a'], padded to 4
            + be(1) + struct.pack('>d', 1.5)      # position [1.5], already aligned to 8
            + be(0) + be(0))                      # velocity [], effort []
    assert parse_joint_state(data) is None
    fields = joint_state_fields(data)
    assert fields.stamp_ns == 7 * 10**9 + 9
    assert fields.name == ('a',)
    assert fields.position.tolist() == [1.5]
    assert fields.velocity.size == fields.effort.size == 0


def test_serialized_bytes_are_rclpys_message() -> None:
    """JointStateSerializer: rclpy reads its bytes back as the message it was given, and they
    equal rclpy's own serialization except in the padding (rclpy's is left uninitialised)."""
    rng = random.Random(5)
    for msg in _messages(500):
        names = list(msg.name)
        writer = JointStateSerializer(names, msg.header.frame_id)
        arrays = [np.array(a, dtype=np.float64) for a in (msg.position, msg.velocity, msg.effort)]
        ns = rng.randint(-10**12, 2**31 * 10**9 - 1)
        m.set_stamp(msg.header.stamp, ns)
        data = writer.serialize(ns, *arrays)
        back = deserialize_message(data, JointState)
        assert back.header == msg.header
        assert back.name == names
        for got, want in zip((back.position, back.velocity, back.effort), arrays, strict=True):
            assert np.array(got, dtype=np.float64).tobytes() == want.tobytes()
        theirs = serialize_message(msg)
        assert len(theirs) >= len(data)
        assert all(a == b or b == 0 for a, b in zip(theirs, data, strict=False))
        assert parse_joint_state(data) is not None
