"""fara_common.cdr.topic: a topic decoded at once gives, message by message, what rosbags
decodes (joints in the order joint1..3, NaN for an empty sequence), whatever the mix of
layouts, byte orders and lengths; a layout the reference deserializer disagrees with is
skipped whole, and every skipped message is reported."""

from __future__ import annotations

import dataclasses
from typing import Any

from cdr_messages import rosbags_read, serialize_rosbags, typestore
import numpy as np
import pytest

from fara_common import JOINT_NAMES
from fara_common.cdr import topic
from fara_common.cdr.topic import decode_topic

JS = 'sensor_msgs/msg/JointState'
CMD = 'std_msgs/msg/Float64MultiArray'
CLOCK = 'rosgraph_msgs/msg/Clock'


def _js(k: int, names: list[str], sizes: tuple[int, int, int], frame_id: str = '') -> Any:
    t = typestore().types
    stamp = t['builtin_interfaces/msg/Time'](sec=k // 1000, nanosec=(k % 1000) * 1_000_000)
    rng = np.random.default_rng(k)
    return t[JS](header=t['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id),
                 name=names, **{f: rng.normal(size=n) for f, n in
                                zip(('position', 'velocity', 'effort'), sizes, strict=True)})


def _expected(msg: Any) -> tuple[int, list[np.ndarray]]:
    """Stamp and (3,) per field, joints joint1..3, from a rosbags message (NaN: empty)."""
    cols = [list(msg.name).index(j) for j in JOINT_NAMES]
    out = []
    for f in ('position', 'velocity', 'effort'):
        values = np.asarray(getattr(msg, f))
        out.append(values[cols] if values.size else np.full(3, np.nan))
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, out


def _assert_decoded(dec: topic.Decoded, msgs: list[Any]) -> None:
    assert dec.ok.all()
    for i, msg in enumerate(msgs):
        stamp, fields = _expected(msg)
        assert dec.stamp_ns[i] == stamp
        for got, want in zip(dec.fields, fields, strict=True):
            assert got[i].tobytes() == want.tobytes(), i


def test_a_topic_of_mixed_layouts_and_byte_orders_reads_as_rosbags_reads_it() -> None:
    """Joints in another order with an extra joint, an empty effort and a frame id; the
    plain three joints; big and little endian; two layouts of one length (arrays of 2 + 1
    against 1 + 2 values): interleaved, each message gets its own values."""
    shapes = [(['joint3', 'gripper', 'joint1', 'joint2'], (4, 4, 0), 'base_link', True),
              (list(JOINT_NAMES), (3, 3, 3), '', True),
              (list(JOINT_NAMES), (3, 3, 3), '', False),
              (['joint1', 'joint2', 'joint3', 'x'], (4, 0, 4), '', True),
              (['joint1', 'joint2', 'joint3', 'x'], (0, 4, 4), '', True)]
    msgs, datas = [], []
    for k in range(200):
        names, sizes, frame_id, little = shapes[k % len(shapes)]
        msg = _js(k, names, sizes, frame_id)
        msgs.append(msg)
        datas.append(serialize_rosbags(msg, little))
    assert len(datas[3]) == len(datas[4])  # same length, another layout
    warns: list[str] = []
    _assert_decoded(decode_topic('/joint_states', JS, datas, warns, rosbags_read), msgs)
    assert warns == []


def test_beyond_max_templates_layouts_of_one_length_are_decoded_one_by_one() -> None:
    """Frame ids of one length and 12 different texts: 12 layouts of one message length."""
    msgs = [_js(k, list(JOINT_NAMES), (3, 3, 3), f'frame{k % 12:02d}') for k in range(60)]
    warns: list[str] = []
    dec = decode_topic('/t', JS, [serialize_rosbags(m) for m in msgs], warns, rosbags_read)
    _assert_decoded(dec, msgs)
    assert warns == []


def test_a_layout_the_reference_disagrees_with_is_skipped_whole() -> None:
    """A reference that reads one value (or the stamp) differently for the first message of a
    layout: every message of that layout is skipped with the reason; the other layout is read."""
    msgs = [_js(k, list(JOINT_NAMES), (3, 3, 3)) for k in range(10)]
    msgs += [_js(k, list(JOINT_NAMES) + ['x'], (4, 4, 4)) for k in range(10, 14)]
    datas = [serialize_rosbags(m) for m in msgs]

    def off_by_one_ulp(data: bytes, msgtype: str) -> Any:
        msg = rosbags_read(data, msgtype)
        if data == datas[0]:
            position = msg.position.copy()
            position[2] = np.nextafter(position[2], np.inf)
            msg = dataclasses.replace(msg, position=position)
        return msg

    def late(data: bytes, msgtype: str) -> Any:
        msg = rosbags_read(data, msgtype)
        if data == datas[0]:
            t = typestore().types
            header = dataclasses.replace(msg.header, stamp=t['builtin_interfaces/msg/Time'](
                sec=msg.header.stamp.sec, nanosec=msg.header.stamp.nanosec + 1))
            msg = dataclasses.replace(msg, header=header)
        return msg

    for reference, what in ((off_by_one_ulp, 'values'), (late, 'stamp')):
        warns: list[str] = []
        dec = decode_topic('/t', JS, datas, warns, reference)
        assert dec.ok.tolist() == [False] * 10 + [True] * 4
        assert len(warns) == 1
        assert 'skipped 10 of 14' in warns[0] and f'decoded {what} disagree' in warns[0]
        assert 'first at message 0' in warns[0]


def test_undecodable_messages_are_skipped_with_their_reason() -> None:
    msgs = [_js(k, list(JOINT_NAMES), (3, 3, 3)) for k in range(20)]
    datas = [serialize_rosbags(m) for m in msgs]
    datas[7] = datas[7][:40]  # cut inside the names
    datas[9] = b'\x00\x07' + datas[9][2:]  # XCDR2: not taken
    other = _js(11, ['a', 'b', 'c'], (3, 3, 3))
    datas[11] = serialize_rosbags(other)
    warns: list[str] = []
    dec = decode_topic('/t', JS, datas, warns, rosbags_read)
    assert np.flatnonzero(~dec.ok).tolist() == [7, 9, 11]
    assert np.isnan(dec.fields[0][[7, 9, 11]]).all()
    _assert_decoded(topic.Decoded(dec.ok[:7], dec.stamp_ns[:7], [f[:7] for f in dec.fields]),
                    msgs[:7])
    text = '\n'.join(warns)
    assert len(warns) == 3 and 'first at message 7' in text and 'first at message 9' in text
    assert "joint names ['a', 'b', 'c'] do not include joint1, joint2, joint3" in text


def test_trailing_bytes_are_ignored_and_counted() -> None:
    msgs = [_js(k, list(JOINT_NAMES), (3, 3, 3)) for k in range(6)]
    datas = [serialize_rosbags(m) + (b'\x00' * 4 if k % 2 else b'') for k, m in enumerate(msgs)]
    warns: list[str] = []
    _assert_decoded(decode_topic('/t', JS, datas, warns, rosbags_read), msgs)
    assert len(warns) == 1 and '3 messages carry bytes after their last field' in warns[0]


@pytest.mark.parametrize('little_endian', [True, False])
def test_commands_and_clocks_read_as_rosbags_reads_them(little_endian: bool) -> None:
    t = typestore().types
    rng = np.random.default_rng(1)
    tau = rng.normal(size=(30, 3))
    dims = [t['std_msgs/msg/MultiArrayDimension'](label='joints', size=3, stride=3)]
    commands = [serialize_rosbags(t[CMD](layout=t['std_msgs/msg/MultiArrayLayout'](
        dim=dims, data_offset=0), data=v), little_endian) for v in tau]
    commands.append(serialize_rosbags(t[CMD](layout=t['std_msgs/msg/MultiArrayLayout'](
        dim=[], data_offset=0), data=np.zeros(2)), little_endian))
    warns: list[str] = []
    dec = decode_topic('/c', CMD, commands, warns, rosbags_read)
    assert dec.ok.tolist() == [True] * 30 + [False]
    assert dec.fields[0][:30].tobytes() == tau.tobytes()
    assert len(warns) == 1 and '2 values, expected 3 (one per joint)' in warns[0]
    stamps = rng.integers(0, 2**31 * 10**9, 25)
    clocks = [serialize_rosbags(t[CLOCK](clock=t['builtin_interfaces/msg/Time'](
        sec=int(s // 10**9), nanosec=int(s % 10**9))), little_endian) for s in stamps]
    dec = decode_topic('/clock', CLOCK, clocks, warns, rosbags_read)
    assert dec.ok.all() and dec.stamp_ns.tolist() == stamps.tolist() and dec.fields == []
