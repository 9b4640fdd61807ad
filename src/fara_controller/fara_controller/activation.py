"""Which of several controller nodes on one command topic publishes (no ROS import).

Several controller nodes (``fara_proposed``, ``fara_smc``, ...) may run on the same topics;
each has an ``active`` parameter. Every node steps on every state (standby included, so its
state and time origin stay current and a switch is bumpless); only an active one publishes.
A node has a command publisher only while it is not standby, so the publishers on the
command topic are the nodes that are active or activating.

:class:`Activation` is the rule, ticked with the number of publishers on the command topic
(this node's included):

* ``standby``: publishes nothing, has no publisher;
* ``activating`` (lockstep, ``exact`` pairing): has a publisher but publishes nothing until it
  is the only one, so two controllers never answer one state (the lockstep plant waits,
  re-publishes the state after its timeout, and the new node answers it: no step lost);
* ``active``: publishes. An active node that was alone and then sees another fara
  controller's publisher yields: it goes standby and says so (the newer activation wins, so
  setting ``active`` on the new law is the whole switch). Two that became active together
  (neither was ever alone) both stay active and warn once (the plant reports the second
  command publisher as an ERROR): there is no telling which one the operator meant, so the
  operator sets one's ``active`` to false.

Only fara controller nodes count (:func:`split_publishers`: a node with a fara controller's name,
:func:`fara_common.contract.is_controller_node`, or one that publishes its reference time origin
on ``/fara/reference_origin``, the hand-over topic only fara controllers speak). Any
other publisher on the command topic (``ros2 topic pub``, rqt, a teleop node) is foreign: the
node keeps publishing and reports it as an ERROR (it never yields to it, so no intruder can
switch the arm's controller off).

In realtime (``newest`` pairing) an activation is ``active`` at once, and the old node yields
at its first tick after the new one has published (its time origin on
``/fara/reference_origin``, sent with its first command): for a tick or so both publish and
the plant holds the newest command of either, instead of a gap with no command at all.

Either way a node that has just created its publishers publishes only once they are *ready*
(each has matched every reader the graph shows: the recorder's, the plant's), so that nothing
it sends is lost to a reader that is there but not matched yet (a bag would miss the first
references of the new law).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from fara_common.contract import CONTROLLER_NODES, is_controller_node, known

STANDBY, ACTIVATING, ACTIVE = 'standby', 'activating', 'active'
OVERLAP_TICKS = 10
"""Realtime activation: ticks of overlap expected (the old node yielding) before a warning."""


def split_publishers(
    others: Iterable[str], announced: Iterable[str] = (), namespace: str = '/'
) -> tuple[list[str], list[str]]:
    """The other publishers on the command topic (``'/ns/name'``, as the graph names their
    nodes) as ``(controllers, foreign)``.

    A controller is a node of ``namespace`` with a fara controller's name, or one of
    ``announced`` there (the nodes that publish their reference time origin, the hand-over
    topic of the controllers); a node of another namespace is foreign whatever its name; a
    publisher whose node is not discovered yet is neither."""
    names = {*CONTROLLER_NODES, *announced}
    controllers, foreign = [], []
    for name in others:
        if is_controller_node(name, namespace, names):
            controllers.append(name)
        elif known(name):
            foreign.append(name)
    return controllers, foreign


class Activation:
    """The activation state of one controller node (module docstring)."""

    def __init__(self, name: str, active: bool, overlap: bool) -> None:
        self.name = name
        self.overlap = overlap
        """True (realtime): activate at once, accepting a short overlap; False: never
        overlap (lockstep)."""
        self.state = ACTIVE if active else STANDBY
        self.ready = True
        """The publishers have matched every reader the graph shows (see module docstring);
        False from an activation request until a tick says so."""
        self._alone = False
        self._conflict = 0
        self._patience = 1
        """Conflicting ticks before warning (an activation in overlap mode expects some)."""

    @property
    def publishing(self) -> bool:
        """True if this node publishes its commands."""
        return self.state == ACTIVE and self.ready

    @property
    def has_publisher(self) -> bool:
        """True if this node should hold a command publisher."""
        return self.state != STANDBY

    def request(self, active: bool) -> str | None:
        """The ``active`` parameter was set; returns a log line if the state changed."""
        if active and self.state == STANDBY:
            self.state = ACTIVE if self.overlap else ACTIVATING
            self.ready = False
            self._alone, self._conflict = False, 0
            self._patience = OVERLAP_TICKS if self.overlap else 1
            return f'{self.name}: {self.state}'
        if not active and self.state != STANDBY:
            self.state = STANDBY
            return f'{self.name}: standby (requested)'
        return None

    def tick(self, publishers: int, others: Sequence[str] = (),
             ready: bool = True, publishing: bool = True) -> str | None:
        """Take the number of controller publishers on the command topic (ours included), the
        other controllers' node names (foreign publishers excluded: :func:`split_publishers`),
        whether this node's publishers are ready and whether one of the others says it
        publishes (realtime: the old node yields only then); returns a log line if the state
        changed."""
        self.ready = self.ready or ready
        if self.state == ACTIVATING:
            if publishers <= 1 and self.ready:
                self.state, self._alone = ACTIVE, True
                return f'{self.name}: active (the only controller on the command topic)'
            return None
        if self.state != ACTIVE:
            return None
        if publishers <= 1:
            self._alone, self._conflict = True, 0
            return None
        if self.overlap and self._alone and not publishing:
            return None  # the new one is not publishing yet: keep commanding until it is
        if not self.ready:
            return None  # not publishing yet itself: the old one waits for it, no conflict
        self._conflict += 1
        who = ', '.join(others) or f'{publishers - 1} other node(s)'
        if self._alone:
            self.state = STANDBY
            return (f'{self.name}: another active controller on the command topic ({who}): '
                    'going standby')
        if self._conflict == self._patience:
            return (f'{self.name}: other publishers on the command topic since it started '
                    f'({who}): staying active; set active to false on all but one')
        return None
