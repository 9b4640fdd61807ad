"""ROS 2 node ``fara_plant``: the simulated FARA-AT2 (docs/interfaces.md).

Publishes ``joint_states``, ``disturbance_truth``, ``robot_description`` (transient local),
``/diagnostics`` (10 Hz) and, in lockstep, ``/clock``; subscribes
``effort_controller/commands``.

* ``mode: lockstep`` -- the plant is the clock source (it never uses sim time itself): it
  publishes ``joint_states`` k and ``disturbance_truth`` k (and ``/clock`` t_k with the first
  state of every ``clock_period_s``, 100 Hz by default), and integrates
  k -> k+1 when the command for k arrives, as fast as the loop runs. Without a command for
  ``command_timeout_s`` (wall) it counts a timeout, warns (throttled) and re-publishes state k
  so that a late-joining observer and controller can pick up.
* ``mode: realtime`` -- a dedicated thread (:mod:`fara_sim.nodes.pacing`) steps at 1/dt_s
  against absolute monotonic deadlines (no drift) with zero-order hold on the latest valid
  command. Without a valid command for ``command_timeout_s`` (and before the first one) it
  applies the safe torque ``clip(G_c(q) - D qd)``.

  The loop thread runs at SCHED_FIFO ``realtime_priority`` where permitted (warns otherwise).
  Stamps are ``t_k = t_start + k dt_s``: the wall-clock time at start plus the simulated time.
  While the plant keeps up they are the wall-clock deadlines. When it falls behind (a step
  would start more than one period after its deadline: the thread was not scheduled, or a step
  took too long), it does *not* integrate the missed time open loop with the held torque and
  then jump: the missed deadlines are given up, the next step comes at the next deadline and
  is one period of simulated time, as always. The simulated time is stretched: the arm
  stands still while the plant does not run, every consumer sees states exactly ``dt_s``
  apart (the observer's and controller's time base stays the physics'), and the stamps lag
  the wall clock by the time given up. Each such event counts in ``/diagnostics``
  (``stretches``, ``stretched_s``, WARN).

  A fault in the loop thread (an exception from a step; the plant core itself does not raise)
  ends the node: the next ``/diagnostics`` report is ERROR ``realtime loop died``, the error is
  logged and :class:`~fara_sim.nodes.pacing.LoopFault` (a ``SystemExit``) is raised in the
  executor's thread, so the process exits with status 1 and that message, never staying up
  without its loop.

Invalid commands (NaN/Inf, not three values) are rejected and counted; the last valid torque
is kept. More than one publisher on the command topic (two controllers) is warned about once
and reported as ERROR while it lasts. No callback raises (a publish during shutdown is skipped).
The state logic is in :mod:`fara_sim.nodes.plant_core`, the status in
:mod:`fara_sim.nodes.plant_status`; this class only moves data.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from fara_common import JOINT_NAMES
from fara_common.model.robot import urdf_text
from fara_common.ros import messages as m
from fara_common.ros.executor import freeze_heap, run_node
from fara_common.ros.raw_clock import clock_bytes
from fara_common.ros.raw_command import command_values
from fara_common.ros.raw_joint_state import JointStateSerializer
from fara_common.ros.ros_params import ParameterBinding
from fara_sim.nodes.pacing import FixedRateThread, LoopFault, set_switch_interval
from fara_sim.nodes.plant_core import PlantCore
from fara_sim.nodes.plant_status import HARDWARE_ID, Counters, LoopState, PlantHealth
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import (
    PLANT_READ_ONLY,
    PlantNodeConfig,
    plant_config,
    plant_node_config,
    plant_node_specs,
    plant_specs,
)

WATCHDOG_PERIOD_S = 0.01
"""Lockstep: how often (wall) the plant checks for a missing command."""
COMMAND_TOPIC = 'effort_controller/commands'


class PlantNode(Node):
    """The plant node (see module docstring). ``kwargs`` go to :class:`rclpy.node.Node`."""

    def __init__(self, node_name: str = 'fara_plant', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._lock = threading.Lock()
        self._node_params = ParameterBinding(
            self, plant_node_specs(), plant_node_config, self._set_node_config
        )
        self._plant_params = ParameterBinding(
            self, plant_specs(), plant_config, self._set_plant_config, read_only=PLANT_READ_ONLY
        )
        self.core = PlantCore(self._plant_params.config, self._node_params.config)
        self.lockstep = self.core.node_config.mode == 'lockstep'
        if self.get_parameter('use_sim_time').value:
            self.get_logger().warn('the plant is the clock source: ignoring use_sim_time=true')
            self.set_parameters([Parameter('use_sim_time', value=False)])
        # joint_states, disturbance_truth, /clock go out as CDR bytes (raw_joint_state, raw_clock)
        self._js = self._truth = JointStateSerializer(JOINT_NAMES)
        self._js_pub = self.create_publisher(JointState, 'joint_states', m.STATE_QOS)
        self._truth_pub = self.create_publisher(JointState, 'disturbance_truth', m.STATE_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._desc_pub = self.create_publisher(String, 'robot_description', m.LATCHED_QOS)
        self._desc_pub.publish(String(data=urdf_text()))
        self._command_sub = self.create_subscription(
            Float64MultiArray, COMMAND_TOPIC, self._on_command, m.LATEST_QOS, raw=True
        )
        self._health = PlantHealth()
        self._publishers_warned = False
        self._fault_logged = False
        self.create_timer(m.DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)
        self._loop: FixedRateThread | None = None
        self._started = False
        self._done_logged = False
        self._last_publish_ns = time.monotonic_ns()
        if self.lockstep:
            self._clock_pub = self.create_publisher(Clock, '/clock', m.CLOCK_QOS)
            self.create_timer(WATCHDOG_PERIOD_S, self._watchdog)
        else:
            self._wall_origin_ns = time.time_ns()
            self._publish_state()
            # Realtime: the loop thread must get the interpreter lock within a fraction of a
            # period, and the full collection of freeze_heap must not run beside it.
            set_switch_interval()
            freeze_heap()
            self._loop = FixedRateThread(self.core.plant.dt_ns, self._tick, name='fara_plant',
                                         priority=self.core.node_config.realtime_priority)
            self._loop.start()
            if self._loop.priority_error is not None:
                self.get_logger().warn(
                    f'realtime_priority {self._loop.requested_priority}: not permitted '
                    f'({self._loop.priority_error}); the loop runs on the normal scheduler')
        mode = self.core.node_config.mode
        hold = ''
        if self._loop is not None:
            how = (f'SCHED_FIFO priority {self._loop.priority}' if self._loop.priority
                   else 'the normal scheduler')
            hold = f' on {how} (safe torque until the first valid command)'
        self.get_logger().info(f'plant running in {mode} mode{hold}')

    # --- parameters -----------------------------------------------------------------------
    def _set_node_config(self, config: PlantNodeConfig) -> None:
        with self._lock:
            self.core.node_config = config

    def _set_plant_config(self, config: PlantConfig) -> None:
        with self._lock:
            self.core.reconfigure(config)

    # --- callbacks ------------------------------------------------------------------------
    def _on_command(self, raw: bytes) -> None:
        now = time.monotonic_ns()
        data = command_values(raw)  # raw subscription: the values read from the CDR bytes
        with self._lock:  # bytes of no Float64MultiArray at all: rejected like a bad command
            ok = self.core.accept([] if data is None else data, now)
        if not ok:
            what = 'malformed command (no Float64MultiArray)' if data is None else (
                f'rejected command {data[:6]} (need 3 finite values)')
            self.get_logger().warn(
                f'{what}; keeping {self.core.held_nm.tolist()} '
                f'({self.core.rejected_commands} rejected)', throttle_duration_sec=1.0,
            )
        if self.lockstep and self._started and not self._finished():
            self._advance(self.core.held_nm)

    def _advance(self, tau: Any) -> None:
        with self._lock:
            ok = self.core.step(tau)
        if not ok:
            self._log_refusal()
        self._publish_state()

    def _log_refusal(self) -> None:
        self.get_logger().error(
            f'plant step refused ({self.core.last_refusal}); state kept '
            f'({self.core.non_finite_states} refused)', throttle_duration_sec=1.0)

    def _finished(self) -> bool:
        """Lockstep: the simulated time has reached ``stop_after_s`` (if set)."""
        stop = self.core.node_config.stop_after_s
        return stop > 0 and self.core.plant.time_ns >= round(stop * 1e9)

    def _watchdog(self) -> None:
        if not self._started:
            need = self.core.node_config.min_subscribers
            have = self._js_pub.get_subscription_count()
            if have < need:
                self.get_logger().info(f'waiting for {need} joint_states subscribers ({have})',
                                       throttle_duration_sec=2.0)
                return
            self._started = True
            self._publish_state()
            return
        if self._finished():
            if not self._done_logged:
                self._done_logged = True
                self.get_logger().info(
                    f'reached stop_after_s = {self.core.node_config.stop_after_s}'
                    f' s after {self.core.plant.step_count} steps; holding')
            return
        now = time.monotonic_ns()
        if now - self._last_publish_ns > self.core.node_config.command_timeout_s * 1e9:
            self.core.timeouts += 1
            self.get_logger().warn(
                f'no command for step {self.core.plant.step_count} within '
                f'{self.core.node_config.command_timeout_s} s; re-publishing the state '
                f'({self.core.timeouts} timeouts)',
                throttle_duration_sec=2.0,
            )
            self._publish_state()

    def _tick(self) -> None:
        if not self.context.ok():  # shutting down: nothing to publish to
            return
        with self._lock:
            tau, change = self.core.realtime_torque(time.monotonic_ns())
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
        if self.lockstep:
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
        with self._lock:
            p, ns = self.core.plant, self._stamp_ns()
            state = self._js.serialize(ns, p.q_meas, p.qd_meas, p.applied_torque_nm)
            truth = None  # computed only when published and someone listens
            if self.core.node_config.publish_truth and self._truth_pub.get_subscription_count():
                psi = self.core.truth_nm()
                if psi is not None:
                    truth = self._truth.serialize(ns, p.q, p.qd, psi)
        if self.lockstep and self.core.clock_due(ns):
            self._clock_pub.publish(clock_bytes(ns))
        self._js_pub.publish(state)
        if truth is not None:
            self._truth_pub.publish(truth)
        self._last_publish_ns = time.monotonic_ns()

    def _publish_diagnostics(self) -> None:
        """10 Hz: the status of :mod:`fara_sim.nodes.plant_status`; ends the node (raises
        :class:`LoopFault`) once the realtime loop has died."""
        if not self.context.ok():
            return
        c, loop = self.core, self._loop
        publishers = self._command_publishers()
        counters = Counters(c.node_config.mode, c.plant.step_count, c.rejected_commands,
                            c.timeouts, c.non_finite_states, len(publishers),
                            c.timed_out and loop is not None)
        state = None
        if loop is not None:
            last = loop.last_tick_ns
            state = LoopState(
                loop.stretches, loop.stretched_ns, loop.max_late_ns,
                None if last is None else time.monotonic_ns() - last,
                loop.running or loop.stopping,
                None if loop.error is None else f'{type(loop.error).__name__}: {loop.error}',
                loop.priority)
        report = self._health.report(counters, state)
        ns = c.plant.time_ns if self.lockstep else time.time_ns()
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

    def _command_publishers(self) -> list[str]:
        """Nodes publishing on the command topic; warns once when there are several."""
        infos = self.get_publishers_info_by_topic(self._command_sub.topic_name)
        names = [f'{i.node_namespace.rstrip("/")}/{i.node_name}' for i in infos]
        if len(names) > 1 and not self._publishers_warned:
            self._publishers_warned = True
            self.get_logger().warn(
                f'{len(names)} publishers on {self._command_sub.topic_name}: '
                f'{", ".join(sorted(names))}; only one controller may drive the plant')
        elif len(names) <= 1:
            self._publishers_warned = False  # warn again if it happens again
        return names

    def stop_loop(self) -> None:
        """Realtime: stop the loop thread (no state is published after this returns);
        idempotent, nothing to do in lockstep. A bringup stops the plant first with it."""
        if self._loop is not None:
            self._loop.stop()

    def destroy_node(self) -> None:
        """Stop the realtime thread, then destroy the node."""
        self.stop_loop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point ``fara_plant`` (``--ros-args --params-file config/plant.yaml``)."""
    run_node(PlantNode, 'fara_plant', args, __doc__, plant_specs() + plant_node_specs())


if __name__ == '__main__':
    main()
