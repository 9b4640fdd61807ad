"""A node's ``/clock`` subscription (``use_sim_time``) taken raw: the time read from the bytes.

With ``use_sim_time`` rclpy's :class:`~rclpy.time_source.TimeSource` subscribes ``/clock`` and
turns every message into a ``rosgraph_msgs/Clock`` and a ``builtin_interfaces/Time`` before it
sets the node's clock: ~30 us per message here, in the observer and in the controller, which
read their clock only for the /diagnostics stamp (10 Hz), at every /clock of the lockstep plant
(its ``clock_period_s``: 100 Hz by default, every step at ``dt_s``).
:class:`RawClockTimeSource` is that TimeSource with one difference: it subscribes ``/clock`` raw
(same topic, same QoS) and reads ``clock.sec`` and ``clock.nanosec`` from the CDR bytes
(:func:`fara_common.cdr.clock_time`), then does exactly what ``TimeSource.clock_callback`` does
with them (``Time(seconds=sec, nanoseconds=nanosec)``, set on every clock attached). Bytes the
CDR reader does not take (another encapsulation) go through rclpy's deserialization and
``clock_callback`` itself. ``use_sim_time`` set at run time still switches the subscription on
and off (the TimeSource logic is inherited).

:func:`use_raw_clock` swaps it in on a node just built (rclpy's ``Node.__init__`` attached the
default one; rclpy 7.1, see requirements.lock). It relies on rclpy's private TimeSource members
(``_subscribe_to_clock_topic``, ``_clock_sub``, ``_get_node``, ``_last_time_set``,
``_associated_clocks``, ``_on_parameter_event``, ``Node._time_source``): an rclpy update that
renames them breaks it (test/ros/test_ros_raw_clock.py then fails), so rclpy is pinned.
"""

from __future__ import annotations

from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.time import Time
from rclpy.time_source import CLOCK_TOPIC, TimeSource
from rosgraph_msgs.msg import Clock

from fara_common.cdr import clock_time
from fara_common.ros.qos import CLOCK_READER_QOS


class RawClockTimeSource(TimeSource):
    """rclpy's TimeSource, ``/clock`` subscribed raw (see module docstring)."""

    def _subscribe_to_clock_topic(self) -> None:
        if self._clock_sub is None:
            node = self._get_node()
            if node is not None:
                self._clock_sub = node.create_subscription(
                    Clock, CLOCK_TOPIC, self._on_clock_bytes, CLOCK_READER_QOS, raw=True)

    dropped = 0
    """/clock messages dropped: bytes of no Clock, or a time rclpy refuses (negative)."""

    def _on_clock_bytes(self, data: bytes) -> None:
        """Take one /clock message; a bad one is dropped, counted and warned (throttled):
        no input ends the node (rclpy's own TimeSource lets rmw drop undecodable bytes, and
        raised on a negative time)."""
        try:
            self._take(data)
        except Exception as exc:  # noqa: BLE001 - a bad /clock must not end the node
            self.dropped += 1
            node = self._get_node()
            if node is not None:
                node.get_logger().warn(f'/clock message dropped ({self.dropped} so far): '
                                       f'{exc}', throttle_duration_sec=5.0)

    def _take(self, data: bytes) -> None:
        sec_nanosec = clock_time(data)
        if sec_nanosec is None:  # not plain CDR: rclpy decides
            from rclpy.serialization import deserialize_message

            self.clock_callback(deserialize_message(data, Clock))
            return
        sec, nanosec = sec_nanosec
        time = Time(seconds=sec, nanoseconds=nanosec, clock_type=ClockType.ROS_TIME)
        self._last_time_set = time
        for clock in self._associated_clocks:
            clock.set_ros_time_override(time)


def use_raw_clock(node: Node) -> RawClockTimeSource:
    """Replace the TimeSource rclpy's ``Node.__init__`` gave ``node`` by a
    :class:`RawClockTimeSource` (its /clock subscription, if any, is destroyed first) and
    return it (its ``dropped`` count belongs in the node's /diagnostics)."""
    old = node._time_source
    old.detach_node()
    node.remove_on_set_parameters_callback(old._on_parameter_event)
    new = RawClockTimeSource(node=node)
    new.attach_clock(node.get_clock())
    node._time_source = new
    return new
