"""The QoS of every endpoint of the suite, from each topic's role in :mod:`fara_common.contract`.

Publishers offer what a recorder needs to lose nothing; the nodes' own subscriptions ask for
the newest sample only (in lockstep at most one new sample per topic is ever outstanding; in
realtime a node that falls behind works on the newest state instead of a queue of stale ones).
"""

from __future__ import annotations

from typing import Any

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from fara_common.contract import (
    CLOCK_ROLE,
    LATCHED,
    PUBLISHER_DEPTH,
    STATE,
    STATUS,
    STATUS_DEPTH,
    Topic,
)

STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PUBLISHER_DEPTH,
                       reliability=ReliabilityPolicy.RELIABLE)
"""Publishers of data topics (states, estimates, commands, reference) and of /clock."""
LATEST_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE)
"""The nodes' own subscriptions: reliable, the newest sample only."""
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""/robot_description: transient local, depth 1."""
STATUS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STATUS_DEPTH,
                        reliability=ReliabilityPolicy.RELIABLE)
"""/diagnostics."""

_PUBLISHER = {STATE: STATE_QOS, CLOCK_ROLE: STATE_QOS, LATCHED: LATCHED_QOS,
              STATUS: STATUS_QOS}
CLOCK_READER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                              reliability=ReliabilityPolicy.BEST_EFFORT)
"""/clock as rclpy's own time source reads it: best effort, the newest only."""
GATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                      reliability=ReliabilityPolicy.BEST_EFFORT)
"""``fara run``'s gate subscription of /joint_states (rclpy's ``qos_profile_sensor_data``):
best effort, so that it never holds the plant's reliable writer back."""


def recorder_qos(depth: int, reliable: bool, transient: bool) -> QoSProfile:
    """A recorder subscription: keep last ``depth`` (0: keep all), reliable or best effort,
    transient local (a latched topic's) or volatile."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if depth == 0 else HistoryPolicy.KEEP_LAST,
        depth=max(depth, 1),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)


def publisher_qos(topic: Topic) -> QoSProfile:
    """What a publisher of ``topic`` offers (rclpy's time source reads /clock best effort,
    which matches a reliable writer)."""
    return _PUBLISHER[topic.qos]


_INFINITE_NS = 2**63 - 1
"""What the ROS graph reports for an unset (infinite) deadline or lease duration."""


def matches_our_writer(reader: Any) -> bool:
    """True if a reader's QoS (``TopicEndpointInfo.qos_profile`` from the graph) can match the
    suite's volatile, reliable publishers with no deadline and automatic liveliness: it asks
    for no transient local durability, no deadline, no manual liveliness and no finite lease.
    (rclpy's ``qos_check_compatible`` takes the graph's infinite deadline and lease of a
    remote reader for requirements and answers ERROR, so it cannot decide this.)"""
    def unset(duration: Any) -> bool:
        return duration.nanoseconds in (0, _INFINITE_NS)

    return (reader.durability != DurabilityPolicy.TRANSIENT_LOCAL
            and reader.liveliness in (LivelinessPolicy.AUTOMATIC,
                                      LivelinessPolicy.SYSTEM_DEFAULT)
            and unset(reader.deadline) and unset(reader.liveliness_lease_duration))


def ready_publisher(node: Any, publisher: Any) -> bool:
    """True once ``publisher`` has matched every reader the graph of ``node`` shows on its
    topic that can match it: nothing it sends is lost to a reader already discovered."""
    readers = sum(1 for i in node.get_subscriptions_info_by_topic(publisher.topic_name)
                  if matches_our_writer(i.qos_profile))
    return publisher.get_subscription_count() >= readers
