"""Another ROS system on the run's domain: refuse to start, or fail, rather than mix data.

Before any node of the run starts, the domain is watched for :data:`PROBE_S`; while the nodes
connect and once a second during the run, and at the end until the graph has been watched for
:data:`SETTLE_WATCH_S` in all, :class:`ForeignWatch` looks for publishers on the loop's topics
(:data:`fara_common.contract.LOOP_TOPICS`) that are not this run's nodes: a second plant,
observer or controller would mix its messages into this run. This is a quick early check by
sampling; the guarantee is event-based: the plant counts every publisher its command
subscription matched (:mod:`fara_sim.command_sources`) and the recorder every publisher
each of its subscriptions matched (:mod:`fara_recorder.subscriptions`), and the run
fails on either (:mod:`fara_bringup.bringup.verify`).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Mapping
import time
from typing import Any

from fara_bringup.bringup.gate import run_topic
from fara_bringup.bringup.request import RunError
from fara_common.contract import (
    COMMANDS,
    ESTIMATE,
    JOINT_STATES,
    LOOP_TOPICS,
    OBSERVER_NODE,
    PLANT_NODE,
    known,
)
from fara_common.ros.signals import StopRequest

PROBE_S = 1.5
"""How long the domain is watched for a second system before the nodes start (wall s).
Discovery of a participant in another process took 0-0.6 s here."""
SETTLE_WATCH_S = 4.0
"""A run reports success only after the graph was watched this long in all (s, from the
probe on): discovery of another system can take longer than a short lockstep run."""
LISTING_SETTLE_S = 0.5
"""A refusal before the run names another system's topics once they have stayed the same this
long (s)."""
LISTING_LIMIT_S = 2.0
"""At most this long (s) after another system's first endpoint was seen before the refusal."""
SETTLE_TIMEOUT_S = 5.0
"""At most this long (s) waiting at the end for publishers' node names to be discovered."""


def foreign_commands(who: str, domain: int, lockstep: bool) -> RunError:
    """The error of a run whose plant saw ``who`` (not this run's controller) on its command
    topic: in lockstep the plant took no command while it was there, in realtime it drove on
    with the latest, which may be the intruder's; the run is void either way."""
    what = ('the lockstep plant takes no command while such a publisher is there' if lockstep
            else 'the realtime plant drives on with the latest command, which may be its')
    return RunError(f'another ROS system publishes in ROS domain {domain}: {who} on '
                    f'{COMMANDS.name}, not this run\'s controller ({what}: this run is void); '
                    'stop it, or run with --isolated (a domain of its own) or another '
                    'ROS_DOMAIN_ID')


OWN_INPUT_PUBLISHERS = {JOINT_STATES.node_name: PLANT_NODE, ESTIMATE.node_name: OBSERVER_NODE}
"""The run's own publisher of each input the observer and the controller watch (relative names:
the run's namespace, if any, in front of both)."""


def foreign_inputs(extra: Mapping[str, str], domain: int, seen_by: str) -> RunError:
    """The error of a run whose observer or controller (``seen_by``) matched more publishers on
    an input than the run has (``extra``: ``{topic: the names the graph gave, N unnamed}``:
    :meth:`fara_common.ros.graph.InputWatch.extra`): a foreign /joint_states
    re-initialised the observer on its stamp and wedged the lockstep loop; the run is void
    either way."""
    parts = []
    for topic, who in sorted(extra.items()):
        own = OWN_INPUT_PUBLISHERS.get(topic.rsplit('/', 1)[-1])
        others = [w for w in who.split(', ') if w and w.rsplit('/', 1)[-1] != own]
        parts.append(f'{", ".join(others) if others else "a second publisher"} on {topic}'
                     + ('' if own is None else f' beside {own}'))
    return RunError(f'another ROS system publishes in ROS domain {domain}: {"; ".join(parts)} '
                    f'({seen_by} matched it: its messages mix with this run\'s, this run is '
                    'void); stop it, or run with --isolated (a domain of its own) or another '
                    'ROS_DOMAIN_ID')


class ForeignWatch:
    """Publishers on the loop's topics that are not this run's: ``own()`` gives, per topic, the
    names of this run's nodes that may publish there (each once; a name twice: two of that
    node), ``node`` the graph. An endpoint whose node the graph has not named yet is left for
    the next check. :meth:`check` raises RunError naming them."""

    def __init__(self, node: Any, own: Callable[[], Mapping[str, Iterable[str]]],
                 topics: Iterable[str] = LOOP_TOPICS) -> None:
        self.node, self.own, self.topics = node, own, list(topics)
        self._names = {t: run_topic(node, t) for t in self.topics}
        """Each watched topic's name in the run's namespace."""
        self._next = 0.0
        self._since = time.monotonic()

    def found(self) -> dict[str, int]:
        """``{topic: foreign publishers}`` now."""
        own = self.own()
        out = {}
        for t in self.topics:
            names = Counter(i.node_name for i in self.node.get_publishers_info_by_topic(
                self._names[t]) if known(i.node_name))
            names.subtract(Counter(own.get(t, ())))
            if (n := sum(c for c in names.values() if c > 0)) > 0:
                out[t] = n
        return out

    def check(self, every_s: float = 0.0) -> None:
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + every_s
        found = self.found()
        if found:
            domain = self.node.context.get_domain_id()
            listing = ', '.join(f'{t} ({n} publisher{"s" if n > 1 else ""})'
                                for t, n in found.items())
            raise RunError(f'another ROS system already publishes in ROS domain {domain}: '
                           f'{listing}; stop it, or run with --isolated (a domain of its own) '
                           f'or another ROS_DOMAIN_ID')

    def unnamed(self) -> bool:
        """True while a publisher on the loop's topics has no discovered node name yet."""
        return any(not known(i.node_name) for t in self.topics
                   for i in self.node.get_publishers_info_by_topic(self._names[t]))

    def settle(self, spin: Callable[[], None], stop: StopRequest,
               watch_s: float = SETTLE_WATCH_S, timeout_s: float = SETTLE_TIMEOUT_S) -> None:
        """At the end of a run, before it reports success: watch until the graph has been
        watched for ``watch_s`` in all and every publisher on the loop's topics has a node name
        (up to ``timeout_s``), then :meth:`check` once more."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and (
                time.monotonic() - self._since < watch_s or self.unnamed()):
            stop.check()
            spin()
        self.check()

    def probe(self, spin: Callable[[], None], stop: StopRequest,
              duration_s: float = PROBE_S) -> None:
        """Watch the graph for ``duration_s`` before the run's nodes exist. Another system's
        endpoints are discovered one after another, so once one is seen the refusal waits
        until what is seen has not changed for :data:`LISTING_SETTLE_S` (at most
        :data:`LISTING_LIMIT_S`): the message names every topic it publishes on."""
        self._since = time.monotonic()
        end = self._since + duration_s
        seen: dict[str, int] = {}
        changed = 0.0
        while True:
            now = time.monotonic()
            found = self.found()
            if found and not seen:  # the first sighting: the refusal comes within the limit
                end = max(end, now + LISTING_LIMIT_S)
            if found != seen:
                seen, changed = found, now
            elif found and now - changed >= LISTING_SETTLE_S:
                break
            if now >= end:
                break
            stop.check()
            spin()
        self.check()
