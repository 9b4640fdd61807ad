"""ROS 2 node ``fara_observer``: the USOSMDO of eq 9 on ``joint_states`` (docs/interfaces.md).

On ``joint_states`` k the configured ``joints`` are picked by name (any order, extra joints
ignored; a missing joint, a length mismatch or a non-finite position/velocity drops the
message, counted per reason, throttled warning), then
:meth:`fara_observer.core.ObserverCore.update` (stamps, gaps, resets; see there) and
``disturbance_estimate`` k: position = q_k, velocity = y2_hat and effort = psi_hat =
-M_c(q_k) y3_hat (N m), names = ``joints``. A duplicate stamp re-sends the last estimate.
An empty or NaN effort is replaced by the last torque seen on ``effort_controller/commands``
(so a robot without effort sensing works). An oversized message is dropped before it is read.
The node subscribes the commands from the start and
lets the subscription go once :data:`COMMANDS_RELEASE_STATES` states in a row carried a complete
effort (the simulated plant's always do: a delivery and a callback per step saved); a state
without one subscribes them again (WARN; until the next command the fallback is the last one
seen). ``/diagnostics`` at 10 Hz: status
"fara_observer: estimate". The gains ``xi1``, ``xi2``, ``gamma`` are live-reconfigurable.
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from fara_common.cdr import JointStateSerializer
from fara_common.contract import COMMANDS, ESTIMATE, JOINT_STATES, OBSERVER_NODE
from fara_common.joints import (
    MALFORMED,
    MAX_MESSAGE_BYTES,
    TOO_LARGE,
    JointSelector,
    command_vector,
)
from fara_common.model.robot import RobotModel
from fara_common.ros import messages as m
from fara_common.ros.decode import command_values, joint_state_fields
from fara_common.ros.executor import run_node
from fara_common.ros.node_diagnostics import NodeDiagnostics
from fara_common.ros.qos import LATEST_QOS, STATE_QOS
from fara_common.ros.raw_clock import use_raw_clock
from fara_common.ros.ros_params import ParameterBinding
from fara_observer.config import ObserverSetup, observer_setup, observer_specs
from fara_observer.core import NEW, REPEAT, ObserverCore

COMMANDS_RELEASE_STATES = 1000
"""States in a row with a complete effort after which the command subscription goes (1 s at
1 kHz)."""


class ObserverNode(Node):
    """The observer node (see module docstring). ``kwargs`` go to :class:`rclpy.node.Node`."""

    def __init__(self, node_name: str = OBSERVER_NODE, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._clock_source = use_raw_clock(self)  # /clock read raw (~25 us a step less)
        self._params = ParameterBinding(self, observer_specs(), observer_setup, self._set,
                                        read_only=('joints',))
        setup = self._params.config
        self.core = ObserverCore(RobotModel(), setup.gains, setup.core, setup.stamps)
        self.joints = JointSelector(setup.core.joints)
        self._estimate = JointStateSerializer(self.joints.joints)  # published as CDR bytes
        zeros = [0.0] * self.joints.n
        self._msg = self._estimate.serialize(0, zeros, zeros, zeros)
        self._pub = self.create_publisher(JointState, ESTIMATE.node_name, STATE_QOS)
        self.diagnostics = d = NodeDiagnostics(
            self, 'estimate', {JOINT_STATES.node_name: 1}, self._diagnostic_values)
        # raw: the fields are read from the CDR bytes (fara_common.cdr; ~20 us a state less)
        self.create_subscription(JointState, JOINT_STATES.node_name, d.guarded(
            self._on_state, self._on_error), LATEST_QOS, raw=True,
            event_callbacks=d.matched(JOINT_STATES.node_name))
        self._commands: Any = None
        self._subscribe_commands()

    def _subscribe_commands(self) -> None:
        self._commands = self.create_subscription(
            Float64MultiArray, COMMANDS.node_name,
            self.diagnostics.guarded(self._on_command, self._on_error), LATEST_QOS, raw=True)

    def _follow_effort(self) -> None:
        """The command subscription: kept while states may lack effort (see module doc)."""
        streak = self.core.effort_streak
        if self._commands is not None and streak >= COMMANDS_RELEASE_STATES:
            self.destroy_subscription(self._commands)
            self._commands = None
            self.get_logger().info(f'{streak} states in a row carried their effort: '
                                   f'{COMMANDS.name} no longer subscribed')
        elif self._commands is None and streak == 0:
            self._subscribe_commands()
            self.diagnostics.warn(f'a state without effort: {COMMANDS.name} subscribed again '
                                  '(its last torque stands in for the missing effort)')

    def _set(self, setup: ObserverSetup) -> None:
        self.core.set_gains(setup.gains)
        self.core.configure(setup.core, setup.stamps)
        self.get_logger().info(f'observer: {setup}')

    def _on_error(self, exc: Exception) -> None:
        self.core.restart()  # the failed update may have left the estimate half-done

    def _on_command(self, raw: bytes) -> None:
        if len(raw) > MAX_MESSAGE_BYTES:  # before any decoding
            self._drop('command_' + TOO_LARGE)
            return
        data = command_values(raw)  # raw subscription: the values read from the CDR bytes
        if data is None:  # no Float64MultiArray at all
            self._drop('command_' + MALFORMED)
            return
        tau = command_vector(data, self.joints.n)
        if isinstance(tau, str):
            self._drop('command_' + tau)
        else:
            self.core.on_command(tau)

    def _drop(self, reason: str) -> None:
        self.core.drop(reason)
        self.diagnostics.warn(f'message dropped: {reason}', reason)

    def _on_state(self, data: bytes) -> None:
        if len(data) > MAX_MESSAGE_BYTES:  # before any decoding
            self._drop('state_' + TOO_LARGE)
            return
        msg = joint_state_fields(data)
        if msg is None:
            self._drop('state_' + MALFORMED)
            return
        sel = self.joints.state(msg.name, msg.position, msg.velocity, msg.effort)
        if isinstance(sel, str):
            self._drop('state_' + sel)
            return
        core = self.core
        ns = msg.stamp_ns
        kind = core.update(ns, sel.position, sel.velocity, sel.effort)
        if (self._commands is None) if core.effort_streak == 0 else (
                self._commands is not None and core.effort_streak >= COMMANDS_RELEASE_STATES):
            self._follow_effort()
        if core.notice is not None:
            self.diagnostics.notice(core.notice)
            core.notice = None
        if kind == NEW:
            self._msg = self._estimate.serialize(ns, core.q_rad, core.y2_hat, core.psi_hat_nm)
        elif kind != REPEAT:
            return
        self._pub.publish(self._msg)

    def _diagnostic_values(self) -> tuple[dict[str, object], int, str]:
        c = self.core
        values: dict[str, object] = {
            'estimates': c.estimates,
            'duplicate_stamps': c.duplicates,
            'older_stamps': c.older,
            'stamp_restarts': c.stamp_restarts,
            'gap_resets': c.gap_resets,
            'substep_resets': c.substep_resets,
            'forward_stamps': c.forward_stamps,
            'estimate_resets': c.resets,
            'substeps': c.substeps,
            'effort_from_command': c.effort_from_command,
            'commands_subscribed': self._commands is not None,
            'dropped_messages': m.counts(c.dropped),
            'clock_dropped': self._clock_source.dropped,
        }
        return values, *self.diagnostics.level_from(
            error={'estimate_resets': c.resets},
            warn={'gap_resets': c.gap_resets, 'stamp_restarts': c.stamp_restarts,
                  'forward_stamps': c.forward_stamps, 'substep_resets': c.substep_resets,
                  'dropped_messages': sum(c.dropped.values()),
                  'clock_dropped': self._clock_source.dropped},
        )


def main(args: list[str] | None = None) -> None:
    """Entry point ``fara_observer`` (``--ros-args --params-file config/observer.yaml``)."""
    run_node(ObserverNode, OBSERVER_NODE, args, __doc__, observer_specs())


if __name__ == '__main__':
    main()
