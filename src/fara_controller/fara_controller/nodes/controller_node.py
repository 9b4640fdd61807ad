"""ROS 2 node ``fara_controller``: the tracking controller (docs/interfaces.md, step 3).

Once it holds ``joint_states`` k and ``disturbance_estimate`` k with the same stamp t_k (newer
than the last step) it calls ``TrackingController.step(q, qd, reference.sample(t), psi_hat)`` and
publishes ``effort_controller/commands`` (ros2_control ``JointGroupEffortController`` layout)
and ``reference`` k; ``/diagnostics`` at 10 Hz of wall (steady) time, stamped with the node
clock (sim time in lockstep).

The reference time is ``t = t_k - t_0`` with t_0 the stamp of the first state the controller
acts on: 0 in lockstep (the sim starts at 0), the start of control in realtime (wall stamps).

Every parameter of :func:`fara_controller.config.controller_specs` is declared; a candidate set
is validated as a whole by :func:`controller_setup` and applied on the next control step
(``controller`` swaps the law, gains/limits/reference likewise).

A step is only taken while some node subscribes to the commands, so that a command is never
lost to a not-yet-matched plant; the lockstep plant re-publishes the state until it is taken.
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from fara_common.mathutil import FloatArray
from fara_common.model.robot import RobotModel
from fara_common.ros import messages as m
from fara_common.ros.executor import run_node
from fara_common.ros.ros_params import ParameterBinding
from fara_controller.config import ControllerSetup, controller_setup, controller_specs


class ControllerNode(Node):
    """The controller node (see module docstring). ``kwargs`` go to :class:`rclpy.node.Node`."""

    def __init__(self, node_name: str = 'fara_controller', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._params = ParameterBinding(self, controller_specs(), controller_setup, self._stage)
        setup = self._params.config
        self.controller = setup.make_controller(RobotModel())
        self.reference = setup.config.reference()
        self._pending: ControllerSetup | None = None
        self._state_ns: int | None = None
        self._q: FloatArray = np.zeros(3)
        self._qd: FloatArray = np.zeros(3)
        self._est_ns: int | None = None
        self._psi_hat: FloatArray = np.zeros(3)
        self.done_ns: int | None = None
        self._origin_ns: int | None = None
        self._cmd = Float64MultiArray()
        self._cmd.layout.dim = [MultiArrayDimension(label='joints', size=3, stride=3)]
        self._ref = m.joint_state()
        self._cmd_pub = self.create_publisher(
            Float64MultiArray, 'effort_controller/commands', m.STATE_QOS
        )
        self._ref_pub = self.create_publisher(JointState, 'reference', m.STATE_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(JointState, 'joint_states', self._on_state, m.LATEST_QOS)
        self.create_subscription(
            JointState, 'disturbance_estimate', self._on_estimate, m.LATEST_QOS
        )
        # Wall (steady) 10 Hz: a timer on the sim-time clock costs ~0.1 ms per /clock message.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(m.DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=steady)

    def _stage(self, setup: ControllerSetup) -> None:
        self._pending = setup

    def _apply(self, setup: ControllerSetup) -> None:
        old = self.controller.law.name
        self.controller.law = setup.make_law()
        self.controller.use_observer = setup.config.use_observer
        self.controller.set_torque_limits(setup.config.torque_limits_nm)
        self.reference = setup.config.reference()
        self.get_logger().info(f'controller: {old} -> {self.controller.law.name} (applied)')

    def _fresh(self, ns: int) -> bool:
        return self.done_ns is None or ns > self.done_ns

    def _on_state(self, msg: JointState) -> None:
        ns = m.stamp_ns(msg.header.stamp)
        if not self._fresh(ns):
            return
        if ns != self._state_ns:
            self._q, self._qd = m.as_vector(msg.position), m.as_vector(msg.velocity)
            self._state_ns = ns
        self._try_step()

    def _on_estimate(self, msg: JointState) -> None:
        ns = m.stamp_ns(msg.header.stamp)
        if not self._fresh(ns):
            return
        if ns != self._est_ns:
            self._psi_hat = m.as_vector(msg.effort)
            self._est_ns = ns
        self._try_step()

    def _try_step(self) -> None:
        ns = self._state_ns
        if ns is None or ns != self._est_ns or self._cmd_pub.get_subscription_count() == 0:
            return
        if self._pending is not None:
            self._apply(self._pending)
            self._pending = None
        if self._origin_ns is None:
            self._origin_ns = ns
        ref = self.reference.sample((ns - self._origin_ns) / m.NS_PER_S)
        step = self.controller.step(self._q, self._qd, ref, self._psi_hat)
        self.done_ns = ns
        self._cmd.data = step.tau_nm.tolist()
        self._cmd_pub.publish(self._cmd)
        if self._ref_pub.get_subscription_count():
            self._ref_pub.publish(m.fill_joint_state(self._ref, ns, ref.q, ref.qd, step.tau_nm))

    def _publish_diagnostics(self) -> None:
        c = self.controller.counters
        values = {
            'controller': self.controller.law.name,
            'steps': c.steps,
            'guard_active_steps': m.ints(c.guard_active),
            'saturated_steps': m.ints(c.saturated),
            'non_finite_steps': c.non_finite,
        }
        now = self.get_clock().now().nanoseconds
        self._diag_pub.publish(m.diagnostics(now, self.get_name(), 'fara_controller', values))


def main(args: list[str] | None = None) -> None:
    """Entry point ``fara_controller`` (``--ros-args --params-file config/controller.yaml``)."""
    run_node(ControllerNode, 'fara_controller', args, __doc__, controller_specs())


if __name__ == '__main__':
    main()
