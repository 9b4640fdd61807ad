"""The QoS of every endpoint of the suite, from each topic's role in :mod:`fara_common.contract`.

Publishers offer what a recorder needs to lose nothing; the nodes' own subscriptions ask for
the newest sample only (in lockstep at most one new sample per topic is ever outstanding; in
realtime a node that falls behind works on the newest state instead of a queue of stale ones).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from fara_common.contract import CLOCK_ROLE, LATCHED, STATE, STATUS, Topic

PUBLISHER_DEPTH = 5000
"""History of every data publisher: a reliable KEEP_LAST writer drops its oldest sample when its
history is full, acknowledged or not, so a recorder process descheduled for 0.6 s on a loaded
machine lost ~640 lockstep states with depth 10. 5000 samples are 5 s at 1 kHz (less in a fast
lockstep run), a few MB per topic."""
STATUS_DEPTH = 10
"""History of /diagnostics (10 Hz) at either end, as diagnostic_updater uses it."""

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


def publisher_qos(topic: Topic) -> QoSProfile:
    """What a publisher of ``topic`` offers (rclpy's time source reads /clock best effort,
    which matches a reliable writer)."""
    return _PUBLISHER[topic.qos]
