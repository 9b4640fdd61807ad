"""ROS 2 node ``fara_controller``: the tracking controller of the paper (the proposed fixed-time
law, SMC or NFTSMC, or a computed-torque baseline) with the observer's disturbance estimate;
docs/interfaces.md has every topic and /diagnostics key.

On each state on ``joint_states`` (with the estimate of the same stamp on
``disturbance_estimate``) it computes the joint torques (N m, saturated at
``torque_limits_nm``) and publishes them on ``effort_controller/commands``, in ``joints``
order, as ros2_control's JointGroupEffortController takes them, and the reference it tracked
on ``reference`` (eq 28: rad, rad/s). The joints are picked by name (any order, extra joints
ignored); a bad message is dropped and counted.

``pairing``: ``exact`` controls each state with the estimate of the same stamp (the lockstep
simulation: the same numbers as the offline loop); ``newest`` acts on each state at once with
the newest estimate at most ``max_estimate_age_s`` old, and without the observer term
otherwise (realtime, a real robot); ``auto`` picks ``exact`` with use_sim_time, else
``newest``.

``controller`` picks the law, and it and every gain may be changed while the node runs (ros2
param set); a set of values is checked as a whole, an invalid one refused with the reason, a
valid one applied from the next step. To switch laws without a bump, run several controller
nodes on the same topics: ``active`` picks the one that publishes (the others follow every
state in standby, publishing nothing). ``fara_controller --controller LAW`` (or ``ros2 run
fara_controller LAW``) runs the node of one law, named ``fara_LAW``, for that.
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Header

from fara_common.cdr import CommandSerializer, JointStateSerializer
from fara_common.contract import (
    COMMANDS,
    CONTROLLER_NODE,
    ESTIMATE,
    JOINT_STATES,
    REFERENCE,
    REFERENCE_ORIGIN,
    split_name,
)
from fara_common.joints import MALFORMED, MAX_MESSAGE_BYTES, TOO_LARGE, JointSelector
from fara_common.model.robot import RobotModel
from fara_common.ros import messages as m
from fara_common.ros.decode import joint_state_fields
from fara_common.ros.executor import wait_acked
from fara_common.ros.graph import publishers
from fara_common.ros.node_diagnostics import NodeDiagnostics
from fara_common.ros.qos import LATCHED_QOS, LATEST_QOS, publisher_qos, ready_publisher
from fara_common.ros.raw_clock import use_raw_clock
from fara_common.ros.ros_params import ParameterBinding
from fara_common.ros.typed import origin_ns, reference_origin
from fara_controller.activation import Activation, split_publishers
from fara_controller.config import ControllerSetup, controller_setup, controller_specs
from fara_controller.core import EXACT, NEWEST, ControllerCore, ControlOutput

ACK_TIMEOUT_S = 0.5
"""Going standby: how long the node waits for its last command and reference to be
acknowledged by every reader before it destroys their publishers (s)."""
ACTIVATION_PERIOD_S = 0.02
"""How often the publishers on the command topic are counted (wall s; see activation.py)."""

SATURATION_BURST = 0.1
"""WARN when some joint saturated on more than this fraction of a diagnostics window."""


class ControllerNode(Node):
    """The controller node (see module docstring): it only moves data.
    :class:`fara_controller.core.ControllerCore` decides when to step (stamps, pairing,
    estimate staleness, time origin), :class:`fara_controller.activation.Activation` who
    publishes; parameters are those of :func:`fara_controller.config.controller_specs`. A step
    is taken only while some node subscribes the commands, so no command is lost to a plant
    not matched yet (the lockstep plant re-publishes the state until it is taken). The
    per-law nodes are this class with its law fixed (:mod:`fara_controller.nodes.law_nodes`).
    ``kwargs`` go to :class:`rclpy.node.Node`."""

    def __init__(self, node_name: str = CONTROLLER_NODE, *, fixed_law: bool = False,
                 **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._clock_source = use_raw_clock(self)  # /clock read raw (~25 us a step less)
        # a per-law node (fixed_law) keeps its law: its `controller` is read-only
        self._params = ParameterBinding(self, controller_specs(), controller_setup, self._stage,
                                        read_only=('controller',) if fixed_law else ())
        setup = self._params.config
        pairing = setup.config.pairing
        if pairing == 'auto':
            pairing = EXACT if self.get_parameter('use_sim_time').value else NEWEST
        self.core = ControllerCore(setup, RobotModel(), pairing)
        self.joints = JointSelector(setup.config.joints)
        n = self.joints.n
        self._cmd = CommandSerializer(n, 'joints')  # commands as CDR bytes (fara_common.cdr)
        self._ref = JointStateSerializer(self.joints.joints)  # reference as CDR bytes
        self.activation = Activation(self.get_name(), setup.config.active, pairing == NEWEST)
        self._cmd_pub: Publisher | None = None
        self._ref_pub: Publisher | None = None
        self._origin_pub: Publisher | None = None
        self._origin_sent: int | None = None
        """The time origin last published on the reference-origin topic (ns)."""
        self._unpublished: ControlOutput | None = None
        self._publishing_others: set[str] = set()
        """Controllers that sent their time origin (they publish) while this node held its
        publishers, and have been on the command topic since: in realtime the old node yields
        only to one of them."""
        self._controllers_seen: set[str] = set()
        """The other controllers on the command topic at the last activation check."""
        self.foreign: list[str] = []
        """Foreign (non-controller) publishers on the command topic now: an ERROR."""
        self.foreign_episodes = 0
        """Last output computed while not publishing (answered if its state is re-sent)."""
        self._sync_publishers()
        self._window = (0, np.zeros(n, dtype=np.int64))
        self._bursts = 0
        self.diagnostics = d = NodeDiagnostics(
            self, 'law', {JOINT_STATES.node_name: 1, ESTIMATE.node_name: 1}, self._report)
        # raw: the fields are read from the CDR bytes (fara_common.cdr; ~20 us a message less)
        self.create_subscription(JointState, JOINT_STATES.node_name, d.guarded(
            self._on_state, self._on_error), LATEST_QOS, raw=True,
            event_callbacks=d.matched(JOINT_STATES.node_name))
        self.create_subscription(JointState, ESTIMATE.node_name, d.guarded(
            self._on_estimate, self._on_error), LATEST_QOS, raw=True,
            event_callbacks=d.matched(ESTIMATE.node_name))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(ACTIVATION_PERIOD_S, self._check_activation, clock=steady)
        self.create_subscription(Header, REFERENCE_ORIGIN.node_name, d.guarded(
            self._on_origin, self._on_error), LATCHED_QOS)
        self.get_logger().info(f'pairing: {pairing}; {self.activation.state}')

    @property
    def controller(self) -> Any:
        """The :class:`~fara_controller.laws.TrackingController` in use."""
        return self.core.controller

    def _stage(self, setup: ControllerSetup) -> None:
        self.core.stage(setup)
        self._log_activation(self.activation.request(setup.config.active))

    # --- activation (several controllers on one command topic) ------------------------
    def _sync_publishers(self) -> None:
        want = self.activation.has_publisher
        if want and self._cmd_pub is None:
            self._cmd_pub = self.create_publisher(
                Float64MultiArray, COMMANDS.node_name, publisher_qos(COMMANDS))
            self._ref_pub = self.create_publisher(JointState, REFERENCE.node_name,
                                                  publisher_qos(REFERENCE))
            self._origin_pub = self.create_publisher(Header, REFERENCE_ORIGIN.node_name,
                                                     publisher_qos(REFERENCE_ORIGIN))
            self._origin_sent = None
            self._publishing_others.clear()
        elif not want and self._cmd_pub is not None:
            for pub in (self._cmd_pub, self._ref_pub):  # what it sent reaches every reader
                if pub is not None:
                    wait_acked(pub, ACK_TIMEOUT_S)  # the interpreter lock free meanwhile
                    self.destroy_publisher(pub)
            if self._origin_pub is not None:
                self.destroy_publisher(self._origin_pub)
            self._cmd_pub = self._ref_pub = self._origin_pub = None

    def _log_activation(self, line: str | None) -> None:
        self._sync_publishers()
        if line is not None and ('going standby' in line or 'staying active' in line):
            self.get_logger().warning(line)
        elif line is not None:
            self.get_logger().info(line)

    def _on_origin(self, msg: Header) -> None:
        """Another controller publishes (it sends its time origin with its first command).
        Not publishing: adopt its time origin (so a switch does not jump the reference when
        the nodes saw their first states at different times); publishing: a node it may yield
        to."""
        if msg.frame_id == self.get_fully_qualified_name():
            return
        if self.activation.has_publisher:  # it publishes beside us (ours not ready yet, too)
            self._publishing_others.add(msg.frame_id)
        if self.activation.publishing:
            return
        ns = origin_ns(msg)
        if ns is not None:
            self.core.origin_ns = ns

    def _share_origin(self) -> None:
        """Publishing: make this node's time origin the one a node activated next takes."""
        origin = self.core.origin_ns
        if origin is not None and origin != self._origin_sent and self._origin_pub is not None:
            self._origin_pub.publish(reference_origin(origin, self.get_fully_qualified_name()))
            self._origin_sent = origin

    def _check_activation(self) -> None:
        act = self.activation
        if not act.has_publisher:
            return
        topic = self._cmd_pub.topic_name
        n = self.count_publishers(topic)
        me = self.get_fully_qualified_name()
        others = [name for _, name in publishers(self, topic) if name != me] if n > 1 else []
        # a node that shares its time origin speaks the hand-over protocol: a fara controller
        speaking = {split_name(name)[1] for _, name in
                    publishers(self, self._origin_pub.topic_name)} if others else set()
        controllers, foreign = split_publishers(others, speaking, self.get_namespace())
        if foreign and not self.foreign:
            self.foreign_episodes += 1
            self.get_logger().error(
                f'foreign publisher(s) on {topic}: {", ".join(foreign)} (not a fara controller: '
                'their commands mix with ours; this node keeps publishing)')
        self.foreign = foreign
        ready = act.ready or (ready_publisher(self, self._cmd_pub)
                              and ready_publisher(self, self._ref_pub))
        # a controller that left the topic must send its origin again when it comes back
        self._publishing_others -= self._controllers_seen - set(controllers)
        self._controllers_seen = set(controllers)
        publishing = any(c in self._publishing_others for c in controllers)
        line = act.tick(1 + len(controllers), controllers, ready, publishing)
        self._log_activation(line)
        if line is not None and not act.has_publisher:
            self.set_parameters([Parameter('active', value=False)])  # says so in its params

    def _on_error(self, exc: Exception) -> None:
        pass  # the core marks a state done only after a complete step: nothing half-done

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
        ns = msg.stamp_ns
        if self.core.on_state(ns, sel.position, sel.velocity):
            self._try_step()
        elif (self._unpublished is not None and self._unpublished.ns == ns
              and self.activation.publishing):
            self._publish(self._unpublished)  # the plant still waits for this state's command

    def _on_estimate(self, data: bytes) -> None:
        if len(data) > MAX_MESSAGE_BYTES:  # before any decoding
            self._drop('estimate_' + TOO_LARGE)
            return
        msg = joint_state_fields(data)
        if msg is None:
            self._drop('estimate_' + MALFORMED)
            return
        psi = self.joints.values(msg.name, msg.effort)
        if isinstance(psi, str):
            self._drop('estimate_' + psi)
            return
        if self.core.on_estimate(msg.stamp_ns, psi):
            self._try_step()

    def _try_step(self) -> None:
        core = self.core
        if not core.ready():
            return
        publishing = self.activation.publishing
        if publishing and self._cmd_pub.get_subscription_count() == 0:
            return
        out = core.step()
        if core.notice is not None:
            self.diagnostics.notice(core.notice)
            core.notice = None
        if out is None:
            return
        if publishing:
            self._publish(out)
        else:
            self._unpublished = out  # standby: state kept current, nothing published

    def _publish(self, out: ControlOutput) -> None:
        self._unpublished = None
        if out.ns == self.core.origin_ns or self._origin_sent is None:
            self._share_origin()
        tau = out.step.tau_nm
        self._cmd_pub.publish(self._cmd.serialize(tau))
        if self._ref_pub.get_subscription_count():
            self._ref_pub.publish(self._ref.serialize(out.ns, out.ref.q, out.ref.qd, tau))

    def _report(self) -> tuple[dict[str, object], bytes, str]:
        core = self.core
        c = core.controller.counters
        steps0, sat0 = self._window
        window = max(c.steps - steps0, 1)
        burst = int(np.max(c.saturated - sat0)) > SATURATION_BURST * window
        self._window = (c.steps, c.saturated.copy())
        self._bursts += int(burst)
        age = core.last_age_ns
        values: dict[str, object] = {
            'controller': core.controller.law.name,
            'steps': c.steps,
            'guard_active_steps': m.ints(c.guard_active),
            'saturated_steps': m.ints(c.saturated),
            'non_finite_steps': c.non_finite,
            'pairing': core.pairing,
            'activation': self.activation.state,
            'publishing': self.activation.publishing,
            'time_origin_ns': 'none' if core.origin_ns is None else core.origin_ns,
            'estimate_age_ms': 'none' if age is None else f'{age / 1e6:.3f}',
            'estimate_age_max_ms': f'{core.take_max_age() / 1e6:.3f}',
            'stale_estimate_steps': core.stale_estimate_steps,
            'duplicate_stamps': core.duplicates,
            'older_stamps': core.older,
            'stamp_restarts': core.stamp_restarts,
            'forward_stamps': core.forward_stamps,
            'dropped_messages': m.counts(core.dropped),
            'clock_dropped': self._clock_source.dropped,
            'saturation_bursts': self._bursts,
            'foreign_command_publishers': ', '.join(self.foreign) or 'none',
            'foreign_publisher_episodes': self.foreign_episodes,
        }
        level, message = self.diagnostics.level_from(
            error={'non_finite_steps': c.non_finite},
            warn={'stale_estimate_steps': core.stale_estimate_steps,
                  'stamp_restarts': core.stamp_restarts,
                  'forward_stamps': core.forward_stamps,
                  'dropped_messages': sum(core.dropped.values()),
                  'clock_dropped': self._clock_source.dropped,
                  'saturation_bursts': self._bursts},
        )
        if self.foreign:
            level = DiagnosticStatus.ERROR
            crowd = f'foreign publisher(s) on the command topic: {", ".join(self.foreign)}'
            message = crowd if message == 'ok' else f'{crowd}; {message}'
        return values, level, message
