"""ROS 2 node ``fara_observer``: the USOSMDO of eq 9 on ``joint_states`` (docs/interfaces.md).

On ``joint_states`` k: ``Usosmdo.update(q_k, qd_k, effort_k, dt)`` with ``dt`` from the stamp
difference (ns / 1e9), then ``disturbance_estimate`` k with position = q_k, velocity = y2_hat and
effort = psi_hat = -M_c(q_k) y3_hat (N m). A state whose stamp is not newer than the last one
is not used; if it repeats the last stamp (the lockstep plant re-publishing for a late joiner)
the last estimate is re-sent unchanged. The gains ``xi1``, ``xi2``, ``gamma`` are parameters,
live-reconfigurable with validation.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import JointState

from fara_common.model.robot import RobotModel
from fara_common.ros import messages as m
from fara_common.ros.executor import run_node
from fara_common.ros.ros_params import ParameterBinding
from fara_observer.config import observer_gains, observer_specs
from fara_observer.observer import ObserverGains, Usosmdo


class ObserverNode(Node):
    """The observer node (see module docstring). ``kwargs`` go to :class:`rclpy.node.Node`."""

    def __init__(self, node_name: str = 'fara_observer', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._params = ParameterBinding(self, observer_specs(), observer_gains, self._set_gains)
        self.observer = Usosmdo(RobotModel(), self._params.config)
        self.last_ns: int | None = None
        self.resets = 0
        self._msg = m.joint_state()
        self._pub = self.create_publisher(JointState, 'disturbance_estimate', m.STATE_QOS)
        self.create_subscription(JointState, 'joint_states', self._on_state, m.LATEST_QOS)

    def _set_gains(self, gains: ObserverGains) -> None:
        self.observer.set_gains(gains)
        self.get_logger().info(f'observer gains: {gains}')

    def _on_state(self, msg: JointState) -> None:
        ns = m.stamp_ns(msg.header.stamp)
        last = self.last_ns
        if last is not None and ns <= last:
            if ns == last:
                self._pub.publish(self._msg)
            return
        if len(msg.position) != 3 or len(msg.velocity) != 3 or len(msg.effort) != 3:
            self.get_logger().warn('joint_states without 3 values', throttle_duration_sec=1.0)
            return
        q, qd = m.as_vector(msg.position), m.as_vector(msg.velocity)
        obs = self.observer
        tau = m.as_vector(msg.effort)
        obs.update(q, qd, tau, 0.0 if last is None else (ns - last) / m.NS_PER_S)
        psi_hat = obs.disturbance_torque_nm()
        if not (m.finite3(psi_hat) and m.finite3(obs.y2_hat)):
            self.resets += 1
            self.get_logger().error('non-finite estimate: reset', throttle_duration_sec=1.0)
            obs.reset()
            obs.update(q, qd, tau, 0.0)
            psi_hat = obs.disturbance_torque_nm()
        self.last_ns = ns
        self._pub.publish(m.fill_joint_state(self._msg, ns, q, obs.y2_hat, psi_hat))


def main(args: list[str] | None = None) -> None:
    """Entry point ``fara_observer`` (``--ros-args --params-file config/observer.yaml``)."""
    run_node(ObserverNode, 'fara_observer', args, __doc__, observer_specs())


if __name__ == '__main__':
    main()
