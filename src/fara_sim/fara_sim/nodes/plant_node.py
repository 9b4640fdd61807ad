"""ROS 2 node ``fara_plant``: the simulated Samsung FARA-AT2 arm of the paper (Table 1), with its
friction and external disturbance (Section 4.1); docs/interfaces.md has every topic and
/diagnostics key.

It publishes the arm's state on ``joint_states`` (rad, rad/s, N m), the true lumped
disturbance on ``disturbance_truth`` (N m; ``publish_truth``), the URDF on
``robot_description`` and its status on /diagnostics (10 Hz); it takes joint torques (N m) on
``effort_controller/commands``, as ros2_control's JointGroupEffortController does.

* ``mode: lockstep`` (the paper's fixed-step simulation): the plant is the clock. It publishes
  state k (and ``/clock``, 100 Hz by default: ``clock_period_s``) and steps to k+1 only once a
  fara controller has answered state k, as fast as the loop runs, so every run gives the same
  numbers. The first state waits for the run's nodes; a state left unanswered for
  ``command_timeout_s`` is sent again; a command while some other node publishes on the command
  topic is dropped and counted.
* ``mode: realtime``: the plant steps every ``dt_s`` of wall time against fixed deadlines (no
  drift), holding the latest valid command. Without one for ``command_timeout_s`` (and before
  the first) it applies a safe torque (gravity compensation with damping). A plant that falls
  behind skips the missed deadlines and says so in /diagnostics (``stretches``,
  ``stretched_s``).

A bad command (NaN or Inf, not three values, not a Float64MultiArray, over 64 KiB) is dropped
and counted; the arm keeps the last valid torque. Parameters come from a file
(config/plant.yaml) or -p; those marked read-only below (the time base, the initial state, the
mode) are fixed for the life of the node, the others may be changed while it runs (ros2 param
set) and apply from the next step.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Int64MultiArray, String

from fara_common import JOINT_NAMES
from fara_common.cdr import JointStateSerializer, clock_bytes
from fara_common.contract import (
    CLOCK,
    COMMANDS,
    DIAGNOSTICS,
    JOINT_STATES,
    PLANT_NODE,
    PLANT_STATUS,
    ROBOT_DESCRIPTION,
    TRUTH,
)
from fara_common.joints import MAX_MESSAGE_BYTES
from fara_common.model.robot import urdf_text
from fara_common.ros import messages as m
from fara_common.ros.decode import command_values
from fara_common.ros.executor import freeze_heap, run_node
from fara_common.ros.graph import endpoint_node, publishers
from fara_common.ros.qos import LATEST_QOS, matches_our_writer, publisher_qos
from fara_common.ros.ros_params import ParameterBinding
from fara_common.ros.typed import plant_status
from fara_sim.core import PlantCore
from fara_sim.pacing import FixedRateThread, LoopFault, TimerTicks, set_switch_interval
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import (
    PLANT_READ_ONLY,
    PlantNodeConfig,
    all_plant_specs,
    plant_config,
    plant_node_config,
    plant_node_specs,
    plant_specs,
)
from fara_sim.plant_status import HARDWARE_ID, Counters, LoopState, PlantHealth

WATCHDOG_PERIOD_S = 0.01
"""Lockstep: how often (wall) the plant checks its gate, a missing command and unnamed
command publishers."""


class PlantNode(Node):
    """The plant node (see module docstring): it only moves data; what the plant decides is in
    :class:`fara_sim.core.PlantCore` (:mod:`fara_sim.lockstep`, :mod:`fara_sim.command_sources`,
    :mod:`fara_sim.pacing`), its status in :mod:`fara_sim.plant_status`. No callback raises (a
    publish during shutdown is skipped). ``kwargs`` go to :class:`rclpy.node.Node`."""

    def __init__(self, node_name: str = PLANT_NODE, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._lock = threading.Lock()
        self._node_params = ParameterBinding(
            self, plant_node_specs(), plant_node_config, self._set_node_config)
        self._plant_params = ParameterBinding(
            self, plant_specs(), plant_config, self._set_plant_config, read_only=PLANT_READ_ONLY)
        self.core = core = PlantCore(self._plant_params.config, self._node_params.config,
                                     namespace=self.get_namespace())
        if self.get_parameter('use_sim_time').value:
            self.get_logger().warn('the plant is the clock source: ignoring use_sim_time=true')
            self.set_parameters([Parameter('use_sim_time', value=False)])
        # joint_states, disturbance_truth, /clock go out as CDR bytes (fara_common.cdr)
        self._js = JointStateSerializer(JOINT_NAMES)
        self._js_pub = self.create_publisher(JointState, JOINT_STATES.node_name,
                                             publisher_qos(JOINT_STATES))
        self._truth_pub = self.create_publisher(JointState, TRUTH.node_name, publisher_qos(TRUTH))
        self._diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS.node_name,
                                               publisher_qos(DIAGNOSTICS))
        self._status_pub = self.create_publisher(Int64MultiArray, PLANT_STATUS.node_name,
                                                 publisher_qos(PLANT_STATUS))
        desc = self.create_publisher(String, ROBOT_DESCRIPTION.node_name,
                                     publisher_qos(ROBOT_DESCRIPTION))
        desc.publish(String(data=urdf_text()))
        self._command_sub = self.create_subscription(
            Float64MultiArray, COMMANDS.node_name, self._on_command, LATEST_QOS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(matched=self._on_matched))
        self._health = PlantHealth()
        self._fault_logged = self._done_logged = False
        self.create_timer(m.DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)
        self._loop: FixedRateThread | TimerTicks | None = None
        self._loop_timer: Any = None
        if core.is_lockstep:
            self._clock_pub = self.create_publisher(Clock, CLOCK.node_name, publisher_qos(CLOCK))
            self.create_timer(WATCHDOG_PERIOD_S, self._watchdog)
            self.get_logger().info('plant running in lockstep mode')
            return
        self._wall_origin_ns = 0
        cfg = core.node_config
        if cfg.gate_node or cfg.min_subscribers:
            self._gate_timer = self.create_timer(WATCHDOG_PERIOD_S, self._realtime_gate)
            self.get_logger().info('plant in realtime mode: the loop starts once its gate opens')
        else:
            self._start_loop()

    def _start_loop(self) -> None:
        """Realtime: state 0 now (its stamp: the wall clock), then the loop thread or timer."""
        core = self.core
        self._wall_origin_ns = time.time_ns()
        self._publish_state()
        # The loop must get the interpreter lock within a fraction of a period (from the
        # recorder's writer thread, in fara run), and the full collection of freeze_heap must
        # not run beside it.
        set_switch_interval()
        freeze_heap()
        if core.node_config.pacing == 'executor':
            self._loop = ticks = TimerTicks(core.plant.dt_ns, self._tick, time.monotonic_ns())
            self._loop_timer = self.create_timer(
                core.plant.dt_ns / 1e9, lambda: ticks.tick(time.monotonic_ns()),
                clock=RclClock(clock_type=ClockType.STEADY_TIME))
            if core.node_config.realtime_priority:
                self.get_logger().warn('realtime_priority applies to pacing: thread only')
            self.get_logger().info('plant running in realtime mode, paced by a timer on its '
                                   'executor (safe torque until the first valid command)')
            return
        self._loop = loop = FixedRateThread(core.plant.dt_ns, self._tick, name=PLANT_NODE,
                                            priority=core.node_config.realtime_priority)
        loop.start()
        if loop.priority_error is not None:
            self.get_logger().warn(
                f'realtime_priority {loop.requested_priority}: not permitted '
                f'({loop.priority_error}); the loop runs on the normal scheduler')
        how = f'SCHED_FIFO priority {loop.priority}' if loop.priority else 'the normal scheduler'
        self.get_logger().info(f'plant running in realtime mode on {how} (safe torque until '
                               'the first valid command)')

    def _realtime_gate(self) -> None:
        """Realtime with a gate: start the loop once the run's nodes listen (as step 0 of a
        lockstep run waits), so that a run's bag holds its first state and every node sees
        it."""
        core = self.core
        if self._loop is not None:  # a tick queued before the timer was destroyed
            return
        if core.sources.unnamed or core.sources.contested:
            self._refresh_sources()
        waiting = core.lockstep.gate(core.node_config, self._js_pub.get_subscription_count(),
                                     self._readers())
        if waiting is not None:
            self.get_logger().info(f'the loop waits for {waiting}', throttle_duration_sec=2.0)
            return
        self.destroy_timer(self._gate_timer)
        self._start_loop()

    # --- parameters -----------------------------------------------------------------------
    def _set_node_config(self, config: PlantNodeConfig) -> None:
        with self._lock:
            self.core.node_config = config

    def _set_plant_config(self, config: PlantConfig) -> None:
        with self._lock:
            self.core.reconfigure(config)

    # --- callbacks ------------------------------------------------------------------------
    def _on_matched(self, event: Any) -> None:
        """A publisher matched or left the command subscription: who publishes now."""
        sources = self.core.sources
        before = sources.foreign
        self._refresh_sources(event.current_count, event.total_count)
        if sources.foreign > before:
            self.get_logger().error(
                f'a publisher that is not a fara controller matched {COMMANDS.name}: '
                f'{sources.describe()}' + ('; lockstep: its commands are not taken, this run '
                                           'is void' if self.core.is_lockstep else ''))
        if self.core.pending_nm is not None:
            self._settle()

    def _refresh_sources(self, matched: int | None = None, total: int | None = None) -> None:
        sources = self.core.sources
        sources.update(sources.matched if matched is None else matched,
                       sources.total if total is None else total,
                       publishers(self, self._command_sub.topic_name))

    def _on_command(self, raw: bytes) -> None:
        # raw subscription: the values read from the CDR bytes (not at all when too large)
        data = None if len(raw) > MAX_MESSAGE_BYTES else command_values(raw)
        with self._lock:
            action = self.core.command(data, time.monotonic_ns())
        if action == 'step':
            self._advance()
        elif action == 'rejected':
            what = (f'command of {len(raw)} bytes (> {MAX_MESSAGE_BYTES}) dropped unread'
                    if len(raw) > MAX_MESSAGE_BYTES else
                    'malformed command (no Float64MultiArray)' if data is None else
                    f'rejected command {data[:6]} (need 3 finite values)')
            self.get_logger().warn(f'{what}; keeping {self.core.held_nm.tolist()} '
                                   f'({self.core.rejected_commands} rejected)',
                                   throttle_duration_sec=1.0)
        elif action == 'contested':
            self._log_contested()

    def _log_contested(self) -> None:
        self.get_logger().error(
            f'command dropped: a publisher that is not a fara controller is on '
            f'{COMMANDS.name} ({self.core.sources.describe()}; '
            f'{self.core.lockstep.contested_commands} dropped)', throttle_duration_sec=1.0)

    def _settle(self) -> bool:
        """A command kept while the graph named the command topic's publishers: take it or
        drop it now if the graph has caught up. True while one is still kept."""
        with self._lock:
            action = self.core.settle(time.monotonic_ns())
        if action == 'step':
            self._advance()
        elif action == 'contested':
            self._log_contested()
        return self.core.pending_nm is not None

    def _advance(self) -> None:
        with self._lock:
            ok = self.core.step(self.core.held_nm)
        if not ok:
            self._log_refusal()
        self._publish_state()

    def _log_refusal(self) -> None:
        self.get_logger().error(
            f'plant step refused ({self.core.last_refusal}); state kept '
            f'({self.core.non_finite_states} refused)', throttle_duration_sec=1.0)

    def _readers(self) -> list[str]:
        """``/ns/name`` of the joint_states subscribers the graph shows that can match the
        state publisher (:func:`fara_common.ros.qos.matches_our_writer`)."""
        return [endpoint_node(i) for i in self.get_subscriptions_info_by_topic(
                    self._js_pub.topic_name) if matches_our_writer(i.qos_profile)]

    def _watchdog(self) -> None:
        core, cfg = self.core, self.core.node_config
        if core.sources.unnamed or core.sources.contested:
            self._refresh_sources()  # names arrive after the endpoints
        if core.pending_nm is not None and self._settle():
            return  # its command is here: the state is answered, not re-published
        step = core.lockstep
        if not step.started:
            waiting = step.gate(cfg, self._js_pub.get_subscription_count(), self._readers())
            if waiting is not None:
                self.get_logger().info(f'step 0 waits for {waiting}', throttle_duration_sec=2.0)
            else:
                self._publish_state()
            return
        if step.finished(cfg, core.plant.time_ns):
            if not self._done_logged:
                self._done_logged = True
                self.get_logger().info(f'reached stop_after_s = {cfg.stop_after_s} s after '
                                       f'{core.plant.step_count} steps; holding')
        elif step.due_republish(cfg, core.plant.time_ns, time.monotonic_ns()):
            self.get_logger().warn(
                f'no command for step {core.plant.step_count} within {cfg.command_timeout_s} '
                f's; re-publishing the state ({step.timeouts} timeouts)',
                throttle_duration_sec=2.0)
            self._publish_state()

    def _tick(self) -> None:
        if not self.context.ok():  # shutting down: nothing to publish to
            return
        with self._lock:
            tau, change = self.core.realtime_torque()
            ok = self.core.step(tau)
        if not ok:
            self._log_refusal()
        if change is True:
            self.get_logger().warn('command timeout: applying the safe torque G_c(q) - D qd')
        elif change is False:
            self.get_logger().info('valid commands received: leaving the safe torque')
        self._publish_state()

    # --- publishing -----------------------------------------------------------------------
    def _stamp_ns(self) -> int:
        """t_k: simulated time (lockstep), wall time at start + simulated time (realtime)."""
        if self.core.is_lockstep:
            return self.core.plant.time_ns
        return self._wall_origin_ns + self.core.plant.time_ns

    def _publish_state(self) -> None:
        try:
            self._publish_state_now()
        except Exception:
            if self.context.ok():
                raise
            # the context went down between the check and the publish (SIGINT): nothing to do

    def _publish_state_now(self) -> None:
        if not self.context.ok():
            return
        core = self.core
        with self._lock:
            p, ns = core.plant, self._stamp_ns()
            state = self._js.serialize(ns, p.q_meas, p.qd_meas, p.applied_torque_nm)
            truth = None  # computed only when published and someone listens
            if core.node_config.publish_truth and self._truth_pub.get_subscription_count():
                psi = core.truth_nm()
                if psi is not None:
                    truth = self._js.serialize(ns, p.q, p.qd, psi)
        if core.is_lockstep and core.clock_due(ns):
            self._clock_pub.publish(clock_bytes(ns))
        self._js_pub.publish(state)
        if truth is not None:
            self._truth_pub.publish(truth)
        core.lockstep.published(time.monotonic_ns())

    def _publish_diagnostics(self) -> None:
        """10 Hz: the status of :mod:`fara_sim.plant_status`; ends the node (raises
        :class:`LoopFault`) once the realtime loop has died."""
        if not self.context.ok():
            return
        c, loop, sources = self.core, self._loop, self.core.sources
        if sources.unnamed or sources.contested:
            self._refresh_sources()  # realtime has no watchdog
        counters = Counters(c.node_config.mode, c.plant.step_count, c.rejected_commands,
                            c.timeouts, c.non_finite_states, len(sources.followed),
                            c.timed_out and loop is not None, sources.foreign,
                            c.lockstep.contested_commands, sources.contested,
                            sources.describe())
        state = None
        if loop is not None:
            last = loop.last_tick_ns
            state = LoopState(
                loop.stretches, loop.stretched_ns, loop.max_late_ns,
                None if last is None else time.monotonic_ns() - last,
                loop.running or loop.stopping,
                None if loop.error is None else f'{type(loop.error).__name__}: {loop.error}',
                loop.priority, c.node_config.pacing)
        report = self._health.report(counters, state)
        self._status_pub.publish(plant_status({
            'steps': counters.steps,
            'foreign_command_publishers': counters.foreign_command_publishers,
            'contested_commands': counters.contested_commands,
            'rejected_commands': counters.rejected_commands,
            'non_finite_states': counters.non_finite_states, 'timeouts': counters.timeouts}))
        ns = c.plant.time_ns if c.is_lockstep else time.time_ns()
        msg = m.diagnostics(ns, f'{self.get_name()}: loop', HARDWARE_ID, report.values,
                            bytes([report.level]), report.message)
        try:
            self._diag_pub.publish(msg)
        except Exception:
            if self.context.ok():
                raise
            return
        if state is not None and state.error is not None:
            text = f'{self.get_name()}: realtime loop died: {state.error}'
            if not self._fault_logged:
                self._fault_logged = True
                self.get_logger().fatal(text)
            raise LoopFault(text)

    @property
    def loop_started(self) -> bool:
        """Realtime: its loop has started (state 0 is out); lockstep: False."""
        return self._loop is not None

    @property
    def stretched_s(self) -> float:
        """Realtime: the simulated time its loop gave up so far (deadlines missed, s); 0 in
        lockstep (``stretched_s`` of its /diagnostics)."""
        return 0.0 if self._loop is None else self._loop.stretched_ns / 1e9

    def stop_loop(self) -> None:
        """Realtime: stop the loop thread or timer (no state is published after this
        returns); idempotent, nothing to do in lockstep. A bringup stops the plant first with
        it."""
        if self._loop is not None:
            self._loop.stop()
        if self._loop_timer is not None:
            self.destroy_timer(self._loop_timer)
            self._loop_timer = None

    def destroy_node(self) -> None:
        """Stop the realtime thread, then destroy the node."""
        self.stop_loop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point ``fara_plant`` (``--ros-args --params-file config/plant.yaml``)."""
    run_node(PlantNode, PLANT_NODE, args, __doc__, all_plant_specs())


if __name__ == '__main__':
    main()
