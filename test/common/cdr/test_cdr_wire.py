"""fara_common.cdr.wire: the alignment rule, the stamp of any message that starts with one,
in both byte orders, and the one run of values of a layout."""

from __future__ import annotations

import struct
import subprocess
import sys

from cdr_messages import joint_states, rosbags_joint_state, serialize_rosbags
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.serialization import serialize_message

from fara_common.cdr.wire import BIG, LITTLE, align, byte_order, read_time, stamp_ns, value_run


def test_alignment_counts_from_the_byte_after_the_encapsulation_header() -> None:
    assert [align(o, 4) for o in range(4, 13)] == [4, 8, 8, 8, 8, 12, 12, 12, 12]
    assert [align(o, 8) for o in (4, 5, 11, 12, 13, 20)] == [4, 12, 12, 12, 20, 20]
    assert [align(o, 1) for o in range(4, 9)] == list(range(4, 9))


def test_the_stamp_of_a_message_that_starts_with_a_header() -> None:
    for msg in joint_states(50):
        want = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        for data in (serialize_message(msg),
                     serialize_rosbags(rosbags_joint_state(msg), little_endian=False)):
            assert stamp_ns(data) == want
            assert read_time(data) == (msg.header.stamp.sec, msg.header.stamp.nanosec)
    diag = DiagnosticArray()
    diag.header.stamp.sec, diag.header.stamp.nanosec = 12, 345
    assert stamp_ns(serialize_message(diag)) == 12 * 10**9 + 345


def test_bytes_of_no_plain_cdr_have_no_stamp() -> None:
    good = b'\x00\x01\x00\x00' + struct.pack('<iI', 1, 2)
    assert stamp_ns(good) == 10**9 + 2
    for bad in (good[:11], b'\x00\x03' + good[2:], b'\x00\x07' + good[2:],
                b'\x01\x00' + good[2:], b''):
        assert stamp_ns(bad) is None and read_time(bad) is None


def test_the_byte_order_comes_from_the_encapsulation_header() -> None:
    msg = joint_states(1)[0]
    assert byte_order(serialize_message(msg)) == LITTLE
    assert byte_order(b'\x00\x01\x00\x00') == LITTLE  # the header alone is enough
    assert byte_order(serialize_rosbags(rosbags_joint_state(msg), little_endian=False)) == BIG
    for bad in (b'\x00\x01\x00', b'\x00\x02\x00\x00', b'\x01\x01\x00\x00', b''):
        assert byte_order(bad) is None


def test_the_value_run_holds_every_sequence() -> None:
    """Reading the run with one frombuffer and slicing gives each sequence's own values."""
    data = np.arange(40, dtype='<f8').tobytes()
    fields = ((4 + 8, 3), (4 + 48, 0), (4 + 56, 2), (4 + 80, 1))
    start, count, slices = value_run(fields)
    run = np.frombuffer(data, '<f8', count, start)
    for (offset, n), (a, b) in zip(fields, slices, strict=True):
        assert run[a:b].tobytes() == data[offset:offset + 8 * n]
    assert value_run(((20, 0),)) == (4, 0, ((0, 0),))


def test_the_package_and_the_bag_analysis_import_without_ros() -> None:
    """The bag analysis runs where no ROS is installed: fara_common.cdr and the analysis
    modules that read bytes import with rclpy and the message packages unavailable."""
    code = ("import sys\n"
            "for m in ('rclpy', 'sensor_msgs', 'std_msgs', 'rosgraph_msgs',\n"
            "          'builtin_interfaces'):\n"
            "    sys.modules[m] = None\n"
            "import fara_common.cdr, fara_analysis.bag, fara_analysis.integrity\n"
            "import fara_recorder.derived_topics\n")
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
