"""The ROS graph as the suite reads it: publishers by gid and node name, and a ledger of every
publisher a subscription ever matched.

rclpy names the node of an endpoint only once the node's discovery information has arrived
(until then :data:`~fara_common.contract.UNKNOWN_NODE`), and a publisher can come and go
between two looks at the graph. A subscription's *matched* event, on the other hand, counts
every publisher it matched (``total_count``), however short-lived: :class:`PublisherLedger`
keeps, per topic, that count and every ``(gid, node)`` the graph showed at each event, so that
a publisher the graph never named still counts (``total`` above the publishers named).
:class:`InputWatch` holds one for the inputs of a node that may each have so many publishers
(the observer's and controller's /joint_states, fara run's own view of it).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
import threading
import time
from typing import Any

from fara_common.contract import known


def endpoint_node(info: Any) -> str:
    """``/namespace/name`` of the node of a ``TopicEndpointInfo``."""
    return f'{info.node_namespace.rstrip("/")}/{info.node_name}'


def publishers(node: Any, topic: str) -> list[tuple[str, str]]:
    """``(gid hex, /ns/node)`` of every publisher the graph of ``node`` shows on ``topic``."""
    return [(bytes(i.endpoint_gid).hex(), endpoint_node(i))
            for i in node.get_publishers_info_by_topic(topic)]


@dataclass
class TopicLedger:
    """The publishers of one topic."""

    seen: dict[str, str] = field(default_factory=dict)
    """gid -> node name: every publisher the graph showed (its first known name)."""
    total: int = 0
    """Publishers the subscription matched in all (matched event ``total_count``)."""

    @property
    def unnamed(self) -> int:
        """Publishers matched that the graph never named: ``total`` beyond those named, and
        those shown only without a name."""
        named = sum(1 for n in self.seen.values() if known(n))
        return max(self.total - named, len(self.seen) - named, 0)


class PublisherLedger:
    """Every publisher seen per topic (see module docstring); thread-safe."""

    def __init__(self, topics: Iterable[str]) -> None:
        self.topics = {t: TopicLedger() for t in topics}
        self._lock = threading.Lock()

    def see(self, topic: str, found: Iterable[tuple[str, str]], total: int | None = None) -> None:
        """Add the graph's ``(gid, node)`` publishers of ``topic`` (and the subscription's
        matched ``total``, from its event)."""
        with self._lock:
            entry = self.topics[topic]
            if total is not None:
                entry.total = max(entry.total, int(total))
            for gid, node in found:
                if gid not in entry.seen or (not known(entry.seen[gid]) and known(node)):
                    entry.seen[gid] = node

    def listing(self) -> dict[str, list[dict[str, str]]]:
        """``{topic: [{node, gid}]}`` of every publisher seen."""
        with self._lock:
            return {t: [{'node': n, 'gid': g} for g, n in e.seen.items()]
                    for t, e in self.topics.items()}

    def totals(self) -> dict[str, int]:
        """``{topic: publishers matched in all}``."""
        with self._lock:
            return {t: max(e.total, len(e.seen)) for t, e in self.topics.items()}


NAME_WAIT_S = 1.0
"""How long an input's extra publisher may stay unnamed before it is reported so (s)."""


class InputWatch:
    """The publishers that the subscriptions of ``node`` to the inputs ``allowed`` (topic ->
    how many publishers it may have) matched in all, however short-lived: pass
    :meth:`matched` as each subscription's ``event_callbacks``."""

    def __init__(self, node: Any, allowed: Mapping[str, int]) -> None:
        self.node = node
        self.allowed = dict(allowed)
        self.resolved = {t: node.resolve_topic_name(t) for t in self.allowed}
        """Each input's full name (remappings applied)."""
        self.ledger = PublisherLedger(self.allowed)
        self._since: dict[str, float] = {}

    def matched(self, topic: str) -> Any:
        """The ``SubscriptionEventCallbacks`` for the subscription of input ``topic``: each
        matched event adds the graph's publishers of the topic and the event's total."""
        from rclpy.event_handler import SubscriptionEventCallbacks

        return SubscriptionEventCallbacks(
            matched=lambda event: self.see(topic, int(event.total_count)))

    def see(self, topic: str, total: int | None = None) -> list[tuple[str, str]]:
        """Add the graph's publishers of ``topic`` now (and the matched ``total``); returns
        them (none once the context is gone)."""
        if not self.node.context.ok():
            return []
        try:
            found = publishers(self.node, self.resolved[topic])
        except Exception:  # noqa: BLE001 - the context going down
            return []
        self.ledger.see(topic, found, total)
        return found

    def totals(self) -> dict[str, int]:
        """``{full topic name: publishers matched in all}``."""
        return {self.resolved[t]: n for t, n in self.ledger.totals().items()}

    def extra(self) -> dict[str, str]:
        """``{full topic name: who}`` of the inputs whose subscription matched more publishers
        in all than allowed: the node names the graph gave each one (and how many it never
        named). A topic is left out while a publisher the graph shows has no name yet, up to
        :data:`NAME_WAIT_S` (the name follows the endpoint within milliseconds, and the name
        is what the user needs)."""
        out = {}
        totals = self.ledger.totals()
        now = time.monotonic()
        for topic, entry in self.ledger.topics.items():
            if entry.unnamed:
                self.see(topic)  # names arrive after the endpoints
            if totals[topic] <= self.allowed[topic]:
                continue
            since = self._since.setdefault(topic, now)
            if any(not known(n) for _, n in self.see(topic)) and now - since < NAME_WAIT_S:
                continue
            names = sorted({n for n in entry.seen.values() if known(n)})
            unnamed = entry.unnamed
            out[self.resolved[topic]] = ', '.join(
                names + ([f'{unnamed} unnamed'] if unnamed else []))
        return out
