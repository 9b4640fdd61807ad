"""Who commands the plant: the publishers its command subscription matched (no ROS import).

rclpy gives a subscription callback no publisher identity (its message info has no gid, and the
EventsExecutor the suite spins on delivers none at all), so a command cannot be traced to its
sender. What the plant can know for certain is every publisher its subscription *matched*: a
publisher must match a subscription before it can send it anything, and the subscription's
matched event counts every match (``total_count``), however short-lived the publisher. At each
such event (and while a publisher is still unnamed) the node hands :meth:`CommandSources.update`
the matched counts and the graph's publishers of the command topic, ``(gid, node name)``.

Identity is by node name in the plant's namespace (:func:`fara_common.contract
.is_controller_node`): the plant follows the nodes its ``command_sources`` name (by default
every fara controller name; ``fara run`` gives its own controller and standby nodes), in its own
namespace. A publisher of any other name or namespace, one the graph has not named yet, and a
match the graph never showed at all (the publisher left before the graph named it) are not
followed. While such a publisher is matched the plant is *contested*: in lockstep it takes no
command (it could be that publisher's; :class:`~fara_sim.lockstep.Lockstep`), counts them
(``contested_commands``) and reports ERROR, except while the graph is only catching up
(:attr:`CommandSources.catching_up`): then the command waits until the publishers are named
(:meth:`fara_sim.core.PlantCore.settle`); every publisher that was ever matched and not
followed counts in :attr:`CommandSources.foreign` (``foreign_command_publishers`` in
/diagnostics), which ``fara run`` fails on and the bag analysis flags.
"""

from __future__ import annotations

from collections.abc import Iterable

from fara_common.contract import CONTROLLER_NODES, is_controller_node, known


class CommandSources:
    """The command topic's publishers as the plant's subscription matched them; ``names``: the
    node names followed, in ``namespace``."""

    def __init__(self, names: Iterable[str] = CONTROLLER_NODES, namespace: str = '/') -> None:
        self.names = frozenset(names)
        self.namespace = namespace
        self.matched = 0
        """Publishers matched now (the subscription's ``current_count``)."""
        self.total = 0
        """Publishers ever matched (``total_count``)."""
        self.named: dict[str, str] = {}
        """gid -> node name of every publisher the graph ever showed on the topic (the last
        name it gave; unknown until discovered)."""
        self.present: dict[str, str] = {}
        """gid -> node name of the publishers the graph shows now."""
        self.foreign_names: dict[str, str] = {}
        """gid -> node name of every publisher that was ever shown with a name that is not a
        followed controller's."""
        self.contested = False
        """True while a matched publisher is not a followed controller: one named otherwise,
        one not named yet, or a match the graph does not show (updated by :meth:`update`)."""

    def update(self, matched: int, total: int, publishers: Iterable[tuple[str, str]]) -> None:
        """Take the subscription's matched counts and the graph's ``(gid, node)`` publishers."""
        self.matched, self.total = int(matched), max(self.total, int(total))
        self.present = dict(publishers)
        for gid, node in self.present.items():
            if known(node) or gid not in self.named:
                self.named[gid] = node
            if known(node) and not self._follows(node):
                self.foreign_names[gid] = node
        self.contested = (self.unnamed or any(g in self.foreign_names for g in self.present)
                          or self.matched > len(self.followed))

    def _follows(self, node: str) -> bool:
        return is_controller_node(node, self.namespace, self.names)

    @property
    def followed(self) -> list[str]:
        """Node names of the followed controllers publishing on the topic now."""
        return [n for n in self.present.values() if known(n) and self._follows(n)]

    @property
    def catching_up(self) -> bool:
        """True while contested only for want of names: no publisher the graph shows now has a
        foreign name, but one is not named yet, or a match is not shown yet (the graph names an
        endpoint some time after the match; the controller's own publisher at start-up)."""
        return self.contested and not any(g in self.foreign_names for g in self.present)

    @property
    def unnamed(self) -> bool:
        """True while a publisher shown now has no node name yet."""
        return any(not known(n) for n in self.present.values())

    @property
    def foreign(self) -> int:
        """Publishers ever matched that were not followed fara controllers: named otherwise,
        never named (and gone), or matched without the graph ever showing them."""
        never_named = sum(1 for g, n in self.named.items()
                          if not known(n) and g not in self.present)
        unseen = self.total - len(self.named)
        return len(self.foreign_names) + never_named + max(unseen, 0)

    def describe(self) -> str:
        """The publishers that are not followed, for a log line."""
        names = sorted(set(self.foreign_names.values()))
        others = self.foreign - len(self.foreign_names)
        parts = names + ([f'{others} unnamed'] if others > 0 else [])
        if self.unnamed:
            parts.append('a publisher not named yet')
        return ', '.join(parts) or 'none'
