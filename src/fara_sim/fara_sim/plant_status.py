"""The plant node's ``/diagnostics`` status, decided without ROS (diagnostic_updater style).

One status per report, named ``"<node>: loop"`` (``fara_plant: loop``), hardware_id
:data:`HARDWARE_ID`. Its level means something:

* ERROR -- the realtime loop died (the node then exits non-zero) or has not ticked for
  :data:`STALLED_S`; a publisher that is not a fara controller is matched on the command topic
  now, or one was since the last report, or lockstep commands were dropped for it since the
  last report; more than one fara controller publishes commands (two controllers); a plant
  step was refused as non-finite since the last report;
* WARN -- the safe torque is applied (command timeout); the realtime loop fell behind and
  stretched the simulated time since the last report; commands were rejected since the last
  report;
* OK -- otherwise.

The message names every reason, most severe first. The key/values (docs/interfaces.md) are
cumulative since the node started unless said otherwise:

``mode``; ``steps``; ``rejected_commands``; ``timeouts``; ``non_finite_states``;
``command_publishers`` (fara controllers publishing on the command topic now);
``foreign_command_publishers`` (publishers ever matched on the command topic that were not fara
controllers, :mod:`fara_sim.command_sources`) and ``foreign_command_nodes`` (their names);
``contested_commands`` (lockstep commands dropped while such a publisher was matched); in realtime
also ``safe_torque_active`` (True/False), ``stretches`` (times the loop fell more than one period
behind its deadlines and gave them up), ``stretched_s`` (simulated time given up, s: how far the
stamps lag the wall clock), ``max_late_ms`` (largest delay of a step behind its deadline, ms),
``loop_priority`` (SCHED_FIFO priority of the loop thread, 0: the normal scheduler), ``pacing``
(``thread`` or ``executor``) and ``loop`` (``running``, ``stalled``, ``stopped`` or ``dead:
<error>``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

OK, WARN, ERROR = 0, 1, 2
"""Levels, as ``diagnostic_msgs/DiagnosticStatus`` numbers them."""

HARDWARE_ID = 'fara_at2_sim'
STALLED_S = 1.0
"""A live realtime loop without a tick for this long (wall s) is reported as stalled."""


@dataclass(frozen=True)
class LoopState:
    """What the plant's realtime loop reports (see :mod:`fara_sim.pacing`)."""

    stretches: int
    stretched_ns: int
    max_late_ns: int
    since_last_tick_ns: int | None
    """Wall ns since the last tick started; None before the first."""
    running: bool
    error: str | None = None
    priority: int = 0
    """SCHED_FIFO priority of the loop thread in effect (0: the normal scheduler)."""
    pacing: str = 'thread'
    """What paces the steps: the loop thread or a timer on the executor."""


@dataclass(frozen=True)
class Counters:
    """The plant core's counters and state at one report."""

    mode: str
    steps: int
    rejected_commands: int
    timeouts: int
    non_finite_states: int
    command_publishers: int
    safe_torque_active: bool = False
    foreign_command_publishers: int = 0
    contested_commands: int = 0
    contested: bool = False
    """A publisher that is not a fara controller is matched on the command topic now."""
    foreign_command_nodes: str = 'none'
    """Those publishers' node names (or how many were never named)."""


@dataclass(frozen=True)
class Report:
    """One status: level, message and key/values (strings)."""

    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)


@dataclass
class PlantHealth:
    """Turns counters into a :class:`Report`; remembers the counters of the last report so
    that events "since the last report" raise the level only while they happen."""

    _last: dict[str, int] = field(default_factory=dict)

    def report(self, c: Counters, loop: LoopState | None = None) -> Report:
        """The status now (see module docstring)."""
        values: dict[str, object] = {
            'mode': c.mode, 'steps': c.steps, 'rejected_commands': c.rejected_commands,
            'timeouts': c.timeouts, 'non_finite_states': c.non_finite_states,
            'command_publishers': c.command_publishers,
            'foreign_command_publishers': c.foreign_command_publishers,
            'foreign_command_nodes': c.foreign_command_nodes,
            'contested_commands': c.contested_commands,
        }
        errors: list[str] = []
        warnings: list[str] = []
        new = self._since_last('non_finite_states', c.non_finite_states)
        if new:
            errors.append(f'{new} non-finite plant steps refused')
        new = self._since_last('foreign_command_publishers', c.foreign_command_publishers)
        if c.contested or new:
            errors.append(f'{c.foreign_command_publishers} publishers on the command topic '
                          'that are not fara controllers')
        new = self._since_last('contested_commands', c.contested_commands)
        if new:
            errors.append(f'{new} commands dropped: a publisher that is not a fara controller '
                          'was matched')
        if c.command_publishers > 1:
            errors.append(f'{c.command_publishers} publishers on the command topic '
                          '(more than one controller)')
        new = self._since_last('rejected_commands', c.rejected_commands)
        if new:
            warnings.append(f'{new} invalid commands rejected')
        if loop is not None:
            values.update({
                'safe_torque_active': c.safe_torque_active,
                'stretches': loop.stretches,
                'stretched_s': f'{loop.stretched_ns / 1e9:.3f}',
                'max_late_ms': f'{loop.max_late_ns / 1e6:.3f}',
                'loop_priority': loop.priority,
                'pacing': loop.pacing,
            })
            if loop.error is not None:
                state = f'dead: {loop.error}'
                errors.insert(0, f'realtime loop died: {loop.error}')
            elif not loop.running:
                state = 'stopped'
            elif (loop.since_last_tick_ns is not None
                  and loop.since_last_tick_ns > STALLED_S * 1e9):
                state = 'stalled'
                errors.insert(0, f'realtime loop stalled: no step for '
                                 f'{loop.since_last_tick_ns / 1e9:.1f} s')
            else:
                state = 'running'
            values['loop'] = state
            if c.safe_torque_active:
                warnings.append('safe torque (command timeout)')
            new = self._since_last('stretches', loop.stretches)
            if new:
                warnings.append(f'fell behind {new} times: simulated time stretched '
                                f'({loop.stretched_ns / 1e9:.3f} s in all)')
        if errors:
            level, reasons = ERROR, errors + warnings
        elif warnings:
            level, reasons = WARN, warnings
        else:
            level, reasons = OK, ['ok']
        return Report(level, '; '.join(reasons), {k: str(v) for k, v in values.items()})

    def _since_last(self, key: str, value: int) -> int:
        old = self._last.get(key, 0)
        self._last[key] = value
        return value - old
