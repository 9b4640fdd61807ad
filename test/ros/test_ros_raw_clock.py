"""fara_common.ros.raw_clock: a node whose /clock is read from the bytes keeps rclpy's sim time.

The node clock of a node given :func:`use_raw_clock` follows /clock exactly as rclpy's own
TimeSource does (same time, to the nanosecond), and ``use_sim_time`` still switches it on and
off at run time.
"""

from __future__ import annotations

import struct

import pytest
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from fara_common.ros import messages as m
from fara_common.ros import qos
from fara_common.ros.raw_clock import RawClockTimeSource, use_raw_clock
from ros_harness import RosHarness

pytestmark = pytest.mark.ros


def test_the_node_clock_follows_clock_as_rclpys_does(ros: RosHarness) -> None:
    raw = Node('raw_clock_node', context=ros.context,
               parameter_overrides=[Parameter('use_sim_time', value=True)])
    use_raw_clock(raw)
    assert isinstance(raw._time_source, RawClockTimeSource)
    plain = ros.node('plain_clock_node',
                     parameter_overrides=[Parameter('use_sim_time', value=True)])
    ros.add(raw)
    assert [s.raw for s in raw.subscriptions if s.topic_name == '/clock'] == [True]
    source = ros.node('clock_source')
    pub = source.create_publisher(Clock, '/clock', qos.STATE_QOS)
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 2, 10.0)
    msg = Clock()
    for ns in (1, 999_999_999, 1_000_000_000, 12_345_678_901_234):
        m.set_stamp(msg.clock, ns)
        pub.publish(msg)
        assert ros.spin_until(lambda ns=ns: plain.get_clock().now().nanoseconds == ns, 10.0)
        assert ros.spin_until(lambda ns=ns: raw.get_clock().now().nanoseconds == ns, 10.0)
        assert raw.get_clock().now().clock_type == ClockType.ROS_TIME
    # use_sim_time off: the node clock is the system clock again and /clock is not subscribed
    raw.set_parameters([Parameter('use_sim_time', value=False)])
    assert all(s.topic_name != '/clock' for s in raw.subscriptions)
    assert raw.get_clock().now().nanoseconds > 10**18  # wall time, not 12345 s
    raw.set_parameters([Parameter('use_sim_time', value=True)])
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 2, 10.0)
    m.set_stamp(msg.clock, 7)
    pub.publish(msg)
    assert ros.spin_until(lambda: raw.get_clock().now().nanoseconds == 7, 10.0)


def test_a_big_endian_clock_is_read_as_rclpy_reads_it(ros: RosHarness) -> None:
    """/clock bytes in CDR big endian (another middleware's valid encapsulation), published
    raw: the raw clock reads them itself (no rclpy fallback) and gets rclpy's time."""
    raw = Node('raw_clock_be', context=ros.context,
               parameter_overrides=[Parameter('use_sim_time', value=True)])
    source = use_raw_clock(raw)

    def fallback(msg: Clock) -> None:
        raise AssertionError('the big-endian bytes went to rclpy')

    source.clock_callback = fallback
    plain = ros.node('plain_clock_be', parameter_overrides=[Parameter('use_sim_time', value=True)])
    ros.add(raw)
    pub = ros.node('clock_source_be').create_publisher(Clock, '/clock', qos.STATE_QOS)
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 2, 10.0)
    pub.publish(b'\x00\x00\x00\x00' + struct.pack('>iI', 3, 5))
    assert ros.spin_until(lambda: plain.get_clock().now().nanoseconds == 3_000_000_005, 10.0)
    assert ros.spin_until(lambda: raw.get_clock().now().nanoseconds == 3_000_000_005, 10.0)
    assert source.dropped == 0
