"""The recorder's subscriptions: raw, deep, one per topic, and what they see of the graph.

Every topic is subscribed with ``raw=True`` (nothing is deserialized: the callback hands the
serialized bytes and a log time to the sink), reliable with a history of ``queue_depth``
(0: keep all), ``/robot_description`` transient local so the URDF published before the
recorder started is recorded. A publisher that offers only best effort (or volatile for
``/robot_description``) gets the subscription made again with the compatible policy, and a
warning.

Each subscription's events feed :class:`~fara_common.ros.graph.PublisherLedger`: at every
*matched* event the graph's publishers of that topic are added with the subscription's
``total_count``, so a publisher that came and went between two looks at the graph still
counts (``fara.matched_publishers``); *message lost* events count samples the middleware
reports lost (``fara.lost_messages``). While a publisher is still unnamed, its topic is looked
at again every :data:`NAME_PERIOD_S`. A topic remapped (``--ros-args -r /joint_states:=/arm/
joint_states``, as the launch file does in a namespace) is subscribed and looked up under its
new name and recorded under the name it was given.

``joint_states_last`` (the lockstep plant's step-0 gate waits for it): /joint_states is
subscribed only once every other recorded topic of the suite has had a publisher for
:data:`~fara_recorder.config.HOLD_SETTLE_S`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
import importlib
import time
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSPolicyKind

from fara_common.contract import JOINT_STATES, TOPIC_TYPES
from fara_common.errors import DomainError
from fara_common.ros.graph import PublisherLedger, publishers
from fara_common.ros.qos import recorder_qos
from fara_recorder.config import HOLD_SETTLE_S, LATCHED_TOPICS, RecorderConfig

HOLD_CHECK_S = 0.01
"""``joint_states_last``: how often the other subscriptions are checked for a publisher (s)."""
NAME_PERIOD_S = 0.5
"""How often a topic with a publisher the graph has not named yet is looked at again (s)."""
_POLICY_NAMES = {QoSPolicyKind.RELIABILITY: 'reliability', QoSPolicyKind.DURABILITY: 'durability'}

Sink = Callable[[Any, int, bytes], None]
"""``put(connection, log time ns, data)``."""


def message_class(msgtype: str) -> type:
    """The rclpy message class of ``pkg/msg/Type`` (DomainError if not installed)."""
    pkg, _, name = msgtype.split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.msg'), name)
    except (ImportError, AttributeError) as exc:
        raise DomainError(f'message type {msgtype} is not installed ({exc})') from exc


class Subscriptions:
    """The recorder's subscriptions on ``node`` (see module docstring); ``conns`` are the bag's
    connections by topic, ``put`` the sink."""

    def __init__(self, node: Node, config: RecorderConfig, types: Mapping[str, str],
                 conns: Mapping[str, Any], put: Sink) -> None:
        self.node, self.config, self._conns, self._put = node, config, conns, put
        self.closed = False
        self.received: dict[str, list[int]] = {t: [0] for t in types}
        self.lost: dict[str, int] = {t: 0 for t in types}
        self.ledger = PublisherLedger(types)
        self._subs: dict[str, tuple[Any, bool, bool]] = {}
        classes = {t: message_class(m) for t, m in types.items()}
        self.held: tuple[str, type] | None = None
        """(topic, class) of the subscription made only once the others matched."""
        self._matched_since: float | None = None
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # /clock does not run before step 0
        for topic in types:
            if topic == JOINT_STATES.name and config.joint_states_last and len(types) > 1:
                self.held = (topic, classes[topic])
                continue
            self._subscribe(topic, classes[topic], True, topic in LATCHED_TOPICS)
        if self.held is not None:
            self._hold_timer = node.create_timer(HOLD_CHECK_S, self._release_held, clock=steady)
        node.create_timer(NAME_PERIOD_S, self._name_unnamed, clock=steady)

    # --- subscribing --------------------------------------------------------------------
    def _subscribe(self, topic: str, msg_class: type, reliable: bool, transient: bool) -> None:
        qos = recorder_qos(self.config.queue_depth, reliable, transient)
        events = SubscriptionEventCallbacks(
            incompatible_qos=lambda event: self._on_incompatible_qos(topic, msg_class, event),
            matched=lambda event: self._on_matched(topic, event),
            message_lost=lambda event: self._on_lost(topic, event))
        self._subs[topic] = (self.node.create_subscription(
            msg_class, topic, self._callback(topic), qos, raw=True, event_callbacks=events),
            reliable, transient)

    def _callback(self, topic: str) -> Callable[[bytes], None]:
        conn, put, counter = self._conns[topic], self._put, self.received[topic]
        if self.config.log_time == 'receive':
            # System clock when the message is taken. (A callback taking the message info,
            # with the middleware's reception stamp, fails with rclpy 7.1.6's EventsExecutor:
            # "SystemError: null argument to internal routine".)
            now_ns = time.time_ns
        else:
            clock = self.node.get_clock()

            def now_ns() -> int:  # node clock: sim time with use_sim_time
                return clock.now().nanoseconds

        def on_message(data: bytes) -> None:
            if self.closed:
                return
            counter[0] += 1
            put(conn, now_ns(), data)
        return on_message

    def _release_held(self) -> None:
        """``joint_states_last``: subscribe /joint_states once every other subscription of the
        suite has matched a publisher for :data:`HOLD_SETTLE_S`."""
        if self.held is None or self.closed:
            return
        waiting = [t for t, e in self._subs.items()
                   if t in TOPIC_TYPES and e[0].get_publisher_count() < 1]
        if waiting:
            self._matched_since = None
            return
        now = time.monotonic()
        if self._matched_since is None:
            self._matched_since = now
        if now - self._matched_since < HOLD_SETTLE_S:
            return
        topic, msg_class = self.held
        self._subscribe(topic, msg_class, True, False)
        self.held = None
        self.node.destroy_timer(self._hold_timer)
        self.node.get_logger().info(f'every other topic matched a publisher: subscribed {topic}')

    def _on_incompatible_qos(self, topic: str, msg_class: type, event: Any) -> None:
        """A publisher offers a weaker policy than the subscription requests: subscribe again
        with the weaker one (best effort / volatile) so its messages are recorded."""
        entry = self._subs.get(topic)
        if entry is None or self.closed:
            return
        sub, reliable, transient = entry
        kind = event.last_policy_kind
        if kind == QoSPolicyKind.RELIABILITY and reliable:
            reliable = False
        elif kind == QoSPolicyKind.DURABILITY and transient:
            transient = False
        else:
            return
        self.node.get_logger().warning(
            f'{topic}: a publisher offers a weaker QoS {_POLICY_NAMES[kind]} than the recorder '
            f'requested; subscribing {"reliable" if reliable else "best effort"}, '
            f'{"transient local" if transient else "volatile"} instead'
            + ('' if reliable else ' (best effort: messages may be lost)'))
        self.node.destroy_subscription(sub)
        self._subscribe(topic, msg_class, reliable, transient)

    # --- what the events say ------------------------------------------------------------
    def _on_matched(self, topic: str, event: Any) -> None:
        self.see(topic, event.total_count)

    def _on_lost(self, topic: str, event: Any) -> None:
        self.lost[topic] += int(event.total_count_change)

    def see(self, topic: str, total: int | None = None) -> None:
        """Add the graph's publishers of ``topic`` (under its remapped name: a launch file in
        a namespace remaps the recorder's topics there) to the ledger."""
        if not self.node.context.ok():
            return
        try:
            found = publishers(self.node, self.node.resolve_topic_name(topic))
        except Exception:  # noqa: BLE001 - the context going down
            return
        self.ledger.see(topic, found, total)

    def _name_unnamed(self) -> None:
        if self.closed:
            return
        for topic, entry in self.ledger.topics.items():
            if entry.unnamed:
                self.see(topic)

    # --- state --------------------------------------------------------------------------
    def matched_publishers(self) -> dict[str, int]:
        """Publishers each subscription has matched now (a held one: 0). A bringup that must
        not lose step 0 waits until its publishers appear here."""
        out = {t: entry[0].get_publisher_count() for t, entry in self._subs.items()}
        if self.held is not None:
            out[self.held[0]] = 0
        return out

    def received_counts(self) -> dict[str, int]:
        """Messages received so far per topic (queued or written)."""
        return {t: c[0] for t, c in self.received.items()}
