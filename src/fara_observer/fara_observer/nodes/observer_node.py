"""ROS 2 node ``fara_observer``: the disturbance observer of the paper (USOSMDO, eq 9);
docs/interfaces.md has every topic and /diagnostics key.

On each state on ``joint_states`` it updates its estimate of the lumped disturbance and
publishes it on ``disturbance_estimate`` with the state's stamp: position = q (rad), velocity =
the observer's velocity estimate (rad/s), effort = psi_hat (N m), one entry per joint of
``joints``. The joints are picked by name (any order, extra joints ignored); a state with a
joint missing, lengths that do not match or a non-finite value is dropped and counted. A state
of the same stamp again gets the same estimate again; a gap longer than ``max_gap_s``, or a
stamp more than ``stamp_reset_s`` back (a replayed bag, a restarted plant), starts the observer
over (counted in /diagnostics); a stamp less far back is ignored and counted.

The observer needs the applied torque: it takes the effort of ``joint_states``, and where a
robot sends none (empty or NaN), the last command on ``effort_controller/commands``. It
listens to the commands until 1000 states in a row (1 s at 1 kHz) carried their effort (the
simulated arm's always do), and again as soon as one does not.

Every parameter but ``joints`` may be changed while it runs (ros2 param set), the gains
``xi1``, ``xi2`` and ``gamma`` included; an invalid value is refused with the reason.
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
    """The observer node (see module docstring): it only moves data; stamps, gaps and resets
    are decided by :class:`fara_observer.core.ObserverCore`. The command subscription goes once
    :data:`COMMANDS_RELEASE_STATES` states in a row carried a complete effort. ``kwargs`` go to
    :class:`rclpy.node.Node`."""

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
