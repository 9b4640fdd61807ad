"""/diagnostics of a fara node per diagnostic_updater conventions, and its input watch.

:class:`NodeDiagnostics` publishes one ``DiagnosticStatus`` at 10 Hz of wall (steady) time,
named ``"<node>: <task>"`` with ``hardware_id`` :data:`~fara_common.ros.messages.HARDWARE_ID`,
stamped with the node clock (sim time in lockstep). Its level:

* ERROR while a watched input topic has more publishers than allowed (a second plant,
  observer or controller on the same topics: warned once per episode, key ``publishers``),
  when its subscription has matched more publishers in all than allowed (the matched event
  counts every one, however short-lived: one that sent a single message and left, which no
  look at the graph sees; keys ``matched_publishers`` and ``extra_publishers``, the names the
  graph gave, or how many it never named), or when an error counter grew since the last
  status;
* WARN when a warning counter grew since the last status (e.g. stale estimates, dropped
  messages, saturation bursts);
* OK otherwise.

:meth:`NodeDiagnostics.guarded` wraps a subscription callback so that no exception ever
ends the node: it is logged (rate-limited), counted in ``callback_errors`` (an ERROR) and
handed to the node's ``on_error`` (which resets what the failed step may have left half-done).

It also rate-limits the node's warnings per key (one line per key per second, with the count
of lines suppressed), so a flood of one bad message cannot hide another.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from std_msgs.msg import String

from fara_common.contract import DIAGNOSTICS, INPUT_PUBLISHERS
from fara_common.ros import messages as m
from fara_common.ros.graph import InputWatch
from fara_common.ros.qos import publisher_qos
from fara_common.ros.typed import input_publishers

Values = dict[str, object]
Report = tuple[Values, bytes, str]
"""``(key/values, level, message)`` of one status."""

WARN_PERIOD_S = 1.0


class NodeDiagnostics:
    """Status ``"<node>: <task>"`` at 10 Hz (see module docstring).

    Args:
        node: the node.
        task: the task part of the status name ("estimate", "law", ...).
        inputs: watched topics and the number of publishers each may have.
        report: called at each publication; returns the status ``(values, level, message)``,
            usually through :meth:`level_from`.
    """

    def __init__(
        self, node: Node, task: str, inputs: Mapping[str, int], report: Callable[[], Report]
    ) -> None:
        self.node = node
        self.name = m.status_name(node.get_name(), task)
        self.inputs = dict(inputs)
        self.report = report
        self.callback_errors = 0
        """Exceptions caught by :meth:`guarded` callbacks."""
        self.publishers: dict[str, int] = {}
        """Watched topics with too many publishers now, and how many."""
        self._last: dict[str, int] = {}
        self._warned_at: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}
        self.inputs_seen = InputWatch(node, self.inputs)
        """Every publisher each watched input's subscription matched (:meth:`matched`)."""
        self._extra_warned: dict[str, int] = {}
        self._extra_sent: dict[str, str] = {}
        self._extra_pub = node.create_publisher(
            String, INPUT_PUBLISHERS.node_name,
            publisher_qos(INPUT_PUBLISHERS)) if self.inputs else None
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS.node_name,
                                          publisher_qos(DIAGNOSTICS))
        # Wall (steady) 10 Hz: a timer on the sim-time clock costs ~0.1 ms per /clock message.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(m.DIAGNOSTICS_PERIOD_S, self.publish, clock=steady)

    def guarded(
        self, callback: Callable[[Any], None], on_error: Callable[[Exception], None]
    ) -> Callable[[Any], None]:
        """``callback`` that never raises (see module docstring)."""
        def run(msg: Any) -> None:
            try:
                callback(msg)
            except Exception as exc:  # noqa: BLE001 - last line of defence of the node
                self.callback_errors += 1
                on_error(exc)
                if self._ready('callback:' + callback.__name__):
                    self.node.get_logger().error(
                        f'{callback.__name__}: {type(exc).__name__}: {exc} (message dropped, '
                        f'{self.callback_errors} so far)')
        return run

    def matched(self, topic: str) -> SubscriptionEventCallbacks:
        """The event callbacks for the subscription of the watched input ``topic``
        (:meth:`fara_common.ros.graph.InputWatch.matched`)."""
        return self.inputs_seen.matched(topic)

    def extra_publishers(self) -> dict[str, str]:
        """``{full topic name: who}`` of the watched inputs whose subscription matched more
        publishers in all than allowed (:meth:`fara_common.ros.graph.InputWatch.extra`)."""
        return self.inputs_seen.extra()

    # --- warnings ---------------------------------------------------------------------
    def warn(self, text: str, key: str | None = None) -> None:
        """Log ``text`` at WARN, at most once per second per ``key`` (default ``text``)."""
        key = key or text
        now = time.monotonic()
        if now - self._warned_at.get(key, -1e9) < WARN_PERIOD_S:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return
        self._warned_at[key] = now
        hidden = self._suppressed.pop(key, 0)
        more = f' ({hidden} more like it in the last {WARN_PERIOD_S:g} s)' if hidden else ''
        self.node.get_logger().warning(text + more)

    def notice(self, notice: tuple[str, str]) -> None:
        """Log a core's ``(level, text)`` notice (info, warn or error; warn/error rate-limited
        by their first words)."""
        level, text = notice
        if level == 'info':
            self.node.get_logger().info(text)
        elif level == 'error':
            key = 'error:' + ' '.join(text.split()[:2])
            if self._ready(key):
                self.node.get_logger().error(text)
        else:
            self.warn(text, 'warn:' + ' '.join(text.split()[:2]))

    def _ready(self, key: str) -> bool:
        now = time.monotonic()
        if now - self._warned_at.get(key, -1e9) < WARN_PERIOD_S:
            return False
        self._warned_at[key] = now
        return True

    # --- level ------------------------------------------------------------------------
    def level_from(
        self, error: Mapping[str, int] | None = None, warn: Mapping[str, int] | None = None
    ) -> tuple[bytes, str]:
        """Level and message from cumulative counters: ERROR if an ``error`` counter grew since
        the last call, else WARN if a ``warn`` counter grew, else OK."""
        grown: dict[str, list[str]] = {'error': [], 'warn': []}
        for kind, counters in (('error', error or {}), ('warn', warn or {})):
            for key, value in counters.items():
                if value > self._last.get(key, 0):
                    grown[kind].append(f'{key} +{value - self._last.get(key, 0)}')
                self._last[key] = value
        if grown['error']:
            return DiagnosticStatus.ERROR, ', '.join(grown['error'] + grown['warn'])
        if grown['warn']:
            return DiagnosticStatus.WARN, ', '.join(grown['warn'])
        return DiagnosticStatus.OK, 'ok'

    def _check_publishers(self) -> dict[str, int]:
        counts = {t: self.node.count_publishers(t) for t in self.inputs}
        for topic, allowed in self.inputs.items():
            n = counts[topic]
            if n > allowed:
                if topic not in self.publishers:
                    self.node.get_logger().error(
                        f'{n} publishers on {topic} (at most {allowed} expected): another '
                        'system on this ROS domain? Its messages mix with ours.')
                self.publishers[topic] = n
            else:
                self.publishers.pop(topic, None)
        return counts

    def _check_matched(self) -> dict[str, str]:
        seen = self.inputs_seen
        extra = seen.extra()
        totals = seen.totals()
        allowed = {seen.resolved[t]: n for t, n in self.inputs.items()}
        for topic, who in extra.items():
            if self._extra_warned.get(topic) != totals[topic]:
                self._extra_warned[topic] = totals[topic]
                self.node.get_logger().error(
                    f'{totals[topic]} publishers matched {topic} in all (at most '
                    f'{allowed[topic]} expected): {who}; another system on this ROS '
                    'domain? Its messages mix with ours.')
        if extra != self._extra_sent and self._extra_pub is not None:
            self._extra_pub.publish(input_publishers(self.node.get_fully_qualified_name(), extra))
            self._extra_sent = dict(extra)
        return extra

    def publish(self) -> None:
        """Publish the status now (also called by the timer)."""
        counts = self._check_publishers()
        extra = self._check_matched()
        values, level, message = self.report()
        values = dict(values)
        values['publishers'] = m.counts(counts)
        totals = self.inputs_seen.totals()
        values['matched_publishers'] = m.counts(totals)
        values['extra_publishers'] = '; '.join(f'{t}: {w}' for t, w in extra.items()) or 'none'
        grown = sum(totals[t] for t in extra)
        if grown > self._last.get('extra_publishers', 0):
            level = DiagnosticStatus.ERROR
            shown = ', '.join(f'{totals[t]} publishers matched {t}' for t in extra)
            message = shown if message == 'ok' else f'{shown}; {message}'
        self._last['extra_publishers'] = grown
        values['callback_errors'] = self.callback_errors
        new_errors = self.callback_errors - self._last.get('callback_errors', 0)
        if new_errors > 0:
            grew = f'callback_errors +{new_errors}'
            level = DiagnosticStatus.ERROR
            message = grew if message == 'ok' else f'{grew}, {message}'
        self._last['callback_errors'] = self.callback_errors
        if self.publishers:
            level = DiagnosticStatus.ERROR
            crowd = ', '.join(f'{n} publishers on {t}' for t, n in self.publishers.items())
            message = crowd if message == 'ok' else f'{crowd}; {message}'
        now = self.node.get_clock().now().nanoseconds
        self._pub.publish(m.diagnostics(now, self.name, m.HARDWARE_ID, values, level, message))
