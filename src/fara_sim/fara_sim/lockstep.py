"""The lockstep plant's protocol with the loop (no ROS import): step 0, one step per command,
the end, and the re-publication of a state nobody answered.

The node asks :class:`Lockstep` and does what it says:

* **Step 0 waits** (:meth:`Lockstep.gate`) until the run's nodes listen: its state publisher has
  matched at least ``min_subscribers`` readers and every reader the graph shows on
  ``joint_states`` (a viewer's included, so none of the run's nodes is still unmatched when step
  0 goes out), the node named ``gate_node`` is among those readers (``fara run``'s own gate,
  which subscribes only once this run's recorder, observer and controller are connected, each
  checked by node name: a count, which outside viewers can fill, is never enough), and the
  command topic is not contested (:mod:`fara_sim.command_sources`).
* **One step per accepted command** (:meth:`Lockstep.on_command`): state k -> k+1 only on a
  valid command while no publisher other than a fara controller is matched on the command
  topic; a rejected command (non-finite, wrong length, malformed) never advances the plant; a
  command while contested is dropped and counted.
* **The end**: no step once the simulated time reaches ``stop_after_s`` (the last state stays
  published).
* **A state nobody answered** (:meth:`Lockstep.due_republish`): after ``command_timeout_s`` of
  wall time without a command the state is re-published with its stamp (counted): a
  late-joining observer and controller pick it up, and a duplicate stamp never makes the
  plant step twice (the controller answers each stamp once).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal

from fara_sim.command_sources import CommandSources
from fara_sim.plant.node_config import PlantNodeConfig

Command = Literal['step', 'rejected', 'contested', 'hold', 'pending']
"""What to do with a command: step with it; nothing (rejected: counted by the core; contested:
counted here); hold it without stepping (before step 0, after the end); or keep it until the
graph names the command topic's publishers (pending: :meth:`fara_sim.core.PlantCore.settle`
decides)."""


class Lockstep:
    """The lockstep protocol's state (see module docstring)."""

    def __init__(self, sources: CommandSources) -> None:
        self.sources = sources
        self.started = False
        """Step 0 has been published."""
        self.contested_commands = 0
        """Commands dropped because a publisher other than a fara controller was matched."""
        self.timeouts = 0
        """States re-published because no command came within ``command_timeout_s``."""
        self.last_publish_ns: int | None = None
        """Monotonic time (ns) of the last state published."""
        self.waiting: str | None = None
        """What step 0 waited for at the last :meth:`gate` (None once it went out)."""

    def gate(self, config: PlantNodeConfig, matched: int,
             readers: Iterable[str]) -> str | None:
        """None once step 0 may go out (then :attr:`started`); else what it waits for.
        ``matched``: readers the state publisher matched; ``readers``: the node names
        (``/ns/name``) of the compatible readers the graph shows on joint_states."""
        names = list(readers)
        need = max(config.min_subscribers, len(names))
        waiting = []
        if matched < need:
            waiting.append(f'{need} joint_states subscribers matched (have {matched})')
        if config.gate_node and self._gate(config) not in names:
            waiting.append(f'the gate node {self._gate(config)} on joint_states')
        if self.sources.contested:
            waiting.append('every command publisher to be a fara controller '
                           f'(not: {self.sources.describe()})')
        if waiting:
            self.waiting = '; '.join(waiting)
            return self.waiting
        self.started, self.waiting = True, None
        return None

    def _gate(self, config: PlantNodeConfig) -> str:
        """The gate node's full name: in the plant's namespace."""
        ns = self.sources.namespace.rstrip('/')
        return f'{ns}/{config.gate_node}'

    @staticmethod
    def finished(config: PlantNodeConfig, time_ns: int) -> bool:
        """The simulated time has reached ``stop_after_s`` (if set)."""
        return config.stop_after_s > 0 and time_ns >= round(config.stop_after_s * 1e9)

    def on_command(self, valid: bool, config: PlantNodeConfig, time_ns: int) -> Command:
        """What a command does (``valid``: the core accepted it)."""
        if not valid:
            return 'rejected'
        if self.sources.contested:
            if self.sources.catching_up:
                return 'pending'
            self.contested_commands += 1
            return 'contested'
        if not self.started or self.finished(config, time_ns):
            return 'hold'
        return 'step'

    def published(self, now_ns: int) -> None:
        """A state went out at monotonic ``now_ns``."""
        self.last_publish_ns = now_ns

    def due_republish(self, config: PlantNodeConfig, time_ns: int, now_ns: int) -> bool:
        """True (counted) if the state waits for its command longer than
        ``command_timeout_s``: re-publish it."""
        if not self.started or self.finished(config, time_ns) or self.last_publish_ns is None:
            return False
        if now_ns - self.last_publish_ns <= config.command_timeout_s * 1e9:
            return False
        self.timeouts += 1
        return True
