"""The ROS graph as the suite reads it: publishers by gid and node name, and a ledger of every
publisher a subscription ever matched.

rclpy names the node of an endpoint only once the node's discovery information has arrived
(until then :data:`~fara_common.contract.UNKNOWN_NODE`), and a publisher can come and go
between two looks at the graph. A subscription's *matched* event, on the other hand, counts
every publisher it matched (``total_count``), however short-lived: :class:`PublisherLedger`
keeps, per topic, that count and every ``(gid, node)`` the graph showed at each event, so that
a publisher the graph never named still counts (``total`` above the publishers named).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
import threading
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
