"""Observer and controller nodes against an outside publisher: joints by name, every bad
message dropped and counted, the node alive after each, a second publisher flagged."""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
import pytest
from ros_support import StateCollector
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from fara_common.ros import messages as m
from fara_common.ros import qos
from fara_controller.nodes.controller_node import ControllerNode
from fara_observer.nodes.observer_node import ObserverNode
from ros_harness import RosHarness

MS = 1_000_000
NAMES = ['joint3', 'gripper_joint', 'joint1', 'joint2']  # a joint_state_broadcaster's order
Q = {'joint1': 0.1, 'joint2': -0.2, 'joint3': 0.3, 'gripper_joint': 0.04}


def state(ns: int, names=NAMES, position=None, velocity=None, effort=None) -> JointState:
    msg = JointState(name=list(names))
    m.set_stamp(msg.header.stamp, ns)
    msg.position = position if position is not None else [Q.get(n, 0.0) for n in names]
    msg.velocity = velocity if velocity is not None else [0.01] * len(names)
    msg.effort = effort if effort is not None else [math.nan] * len(names)  # no effort sensing
    return msg


class Rig:
    """Observer and controller (realtime pairing) fed by an outside publisher."""

    def __init__(self, ros: RosHarness, estimates: bool = False, commands: bool = True) -> None:
        self.ros = ros
        self.obs = ros.add(ObserverNode(context=ros.context))
        self.ctl = ros.add(ControllerNode(context=ros.context))
        out = ros.node('outside')
        self.states = out.create_publisher(JointState, 'joint_states', qos.STATE_QOS)
        # an outside estimate publisher is a second one beside the observer (an ERROR)
        self.estimates_pub = out.create_publisher(
            JointState, 'disturbance_estimate', qos.STATE_QOS) if estimates else None
        # an outside command publisher (for the observer) is foreign to the controller (an
        # ERROR in its status, see test_ros_law_nodes)
        self.commands_pub = out.create_publisher(
            Float64MultiArray, 'effort_controller/commands', qos.STATE_QOS) if commands else None
        probe = ros.node('probe')
        self.estimates = StateCollector(probe, 'disturbance_estimate')
        self.references = StateCollector(probe, 'reference')
        self.commands: list[list[float]] = []
        probe.create_subscription(Float64MultiArray, 'effort_controller/commands',
                                  lambda msg: self.commands.append(list(msg.data)),
                                  qos.STATE_QOS)
        self.status: dict[str, DiagnosticStatus] = {}
        probe.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)
        assert ros.spin_until(lambda: (
            self.states.get_subscription_count() >= 2
            and self.ctl.count_subscribers('effort_controller/commands') >= 2
            and (self.estimates_pub is None
                 or self.estimates_pub.get_subscription_count() >= 2)), 10.0)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            self.status[s.name] = s

    def values(self, name: str) -> dict[str, str]:
        return {kv.key: kv.value for kv in self.status[name].values}

    def dropped(self) -> int:
        return sum(self.obs.core.dropped.values()) + sum(self.ctl.core.dropped.values())

    def send(self, pub, msg, until) -> None:
        pub.publish(msg)
        assert self.ros.spin_until(until, 10.0), msg

    def good(self, ns: int) -> None:
        """A valid state ns: both nodes answer it."""
        self.send(self.states, state(ns), lambda: ns in self.references.by_ns
                  and ns in self.estimates.by_ns)


@pytest.mark.ros
def test_joints_by_name_from_a_broadcaster_with_a_gripper_and_no_effort(ros) -> None:
    rig = Rig(ros)
    rig.commands_pub.publish(Float64MultiArray(data=[1.0, 2.0, 3.0]))
    assert ros.spin_until(lambda: rig.obs.core.last_command_nm.tolist() == [1.0, 2.0, 3.0],
                          10.0)
    for k in range(20):
        rig.good(k * MS)
    stamps = [k * MS for k in range(20)]
    q = rig.estimates.field(0, stamps)
    np.testing.assert_array_equal(q, np.tile([0.1, -0.2, 0.3], (20, 1)))  # model order
    assert rig.obs.core.effort_from_command == 20  # NaN effort: the command stood in
    assert len(rig.commands) >= 20 and np.isfinite(rig.commands).all()
    assert rig.ctl.core.pairing == 'newest' and rig.ctl.core.steps == 20
    # a state missing joint2: dropped, counted, no step
    steps = rig.ctl.core.steps
    rig.send(rig.states, state(20 * MS, names=['joint3', 'joint1']),
             lambda: rig.ctl.core.dropped.get('state_missing_joint') == 1
             and rig.obs.core.dropped.get('state_missing_joint') == 1)
    assert rig.ctl.core.steps == steps
    rig.good(21 * MS)
    assert ros.spin_until(lambda: 'fara_controller: law' in rig.status and 'state_missing_joint=1'
                          in rig.values('fara_controller: law')['dropped_messages'], 5.0)


@pytest.mark.ros
def test_the_command_subscription_goes_while_states_carry_effort_and_comes_back(
        ros, monkeypatch) -> None:
    from fara_observer.nodes import observer_node

    monkeypatch.setattr(observer_node, 'COMMANDS_RELEASE_STATES', 5)
    rig = Rig(ros)
    with_effort = [1.0, 2.0, 3.0, 4.0]
    for k in range(4):
        rig.send(rig.states, state(k * MS, effort=with_effort),
                 lambda k=k: k * MS in rig.estimates.by_ns)
    assert rig.obs.core.effort_streak == 4 and rig.obs._commands is not None
    readers = rig.commands_pub.get_subscription_count()  # the observer's and the probe's
    assert readers == 2
    rig.send(rig.states, state(4 * MS, effort=with_effort), lambda: rig.obs._commands is None)
    assert ros.spin_until(lambda: rig.commands_pub.get_subscription_count() == 1, 5.0)
    assert rig.obs.core.effort_from_command == 0
    # a state without effort: subscribed again, the next command stands in for the effort
    rig.good(5 * MS)
    assert rig.obs._commands is not None and rig.obs.core.effort_from_command == 1
    assert ros.spin_until(lambda: rig.commands_pub.get_subscription_count() == 2, 5.0)
    rig.send(rig.commands_pub, Float64MultiArray(data=[7.0, 8.0, 9.0]),
             lambda: rig.obs.core.last_command_nm.tolist() == [7.0, 8.0, 9.0])
    rig.good(6 * MS)
    assert rig.obs.core.effort_from_command == 2 and rig.obs.core.effort_streak == 0


BAD_STATES = [
    ('two positions', dict(position=[0.1, 0.2])),  # issue 11.1: a ValueError before
    ('two names', dict(names=['joint1', 'joint2'])),
    ('NaN position', dict(position=[0.1, 0.1, math.nan, 0.1])),  # joint1
    ('Inf velocity', dict(velocity=[math.inf, 0.0, 0.0, 0.0])),
    ('effort of two', dict(effort=[1.0, 2.0])),
    ('empty', dict(names=[], position=[], velocity=[], effort=[])),
]


@pytest.mark.ros
def test_every_bad_message_is_dropped_counted_and_the_nodes_keep_working(ros) -> None:
    rig = Rig(ros, estimates=True)
    ns = 0
    rig.good(ns)
    for label, fields in BAD_STATES:
        print(label)
        # the bad state, then a valid one with the same stamp (issue 11.1's sequence)
        ns += MS
        before = rig.dropped()
        rig.send(rig.states, state(ns, **fields), lambda b=before: rig.dropped() >= b + 2)
        rig.good(ns)
    for label, effort in [('two efforts', [1.0, 2.0]), ('NaN effort', [math.nan] * 4)]:
        print(label)
        ns += MS
        bad = state(ns, effort=effort)
        before = rig.ctl.core.dropped.copy()
        rig.send(rig.estimates_pub, bad, lambda b=before: rig.ctl.core.dropped != b)
        rig.good(ns)
    # the controller's last command reached the observer first (depth 1: a later one would
    # replace the bad one in its queue)
    last = rig.references.by_ns[ns][2].tolist()
    assert ros.spin_until(lambda: rig.obs.core.last_command_nm.tolist() == last, 5.0)
    for data in ([1.0, 2.0], [math.nan, 0.0, 0.0], []):
        before = sum(rig.obs.core.dropped.values())
        rig.send(rig.commands_pub, Float64MultiArray(data=data),
                 lambda b=before: sum(rig.obs.core.dropped.values()) == b + 1)
    ns += MS
    rig.good(ns)
    assert rig.ctl.core.dropped == {'state_length': 3, 'state_missing_joint': 1,
                                    'state_non_finite': 2, 'estimate_length': 1,
                                    'estimate_non_finite': 1}, rig.ctl.core.dropped
    assert rig.obs.core.dropped == {'state_length': 3, 'state_missing_joint': 1,
                                    'state_non_finite': 2, 'command_length': 2,
                                    'command_non_finite': 1}, rig.obs.core.dropped
    tau = rig.references.field(2, rig.references.stamps())  # what the controller commanded
    assert len(tau) == ns // MS + 1 and np.isfinite(tau).all()
    names = ('fara_controller: law', 'fara_observer: estimate')

    def dropped_shown() -> bool:
        return all(n in rig.status and 'state_length=3' in rig.values(n)['dropped_messages']
                   for n in names)

    assert ros.spin_until(dropped_shown, 5.0), rig.status
    assert all(rig.status[n].hardware_id == m.HARDWARE_ID for n in names)


@pytest.mark.ros
def test_a_second_publisher_on_the_inputs_is_an_error(ros) -> None:
    rig = Rig(ros, commands=False)
    rig.good(0)
    ok = ('fara_controller: law', 'fara_observer: estimate')
    assert ros.spin_until(lambda: all(
        n in rig.status and rig.status[n].level == DiagnosticStatus.OK for n in ok), 5.0)
    second = ros.node('second_plant').create_publisher(JointState, 'joint_states',
                                                       qos.STATE_QOS)
    assert ros.spin_until(lambda: all(
        rig.status[n].level == DiagnosticStatus.ERROR and 'publishers' in rig.status[n].message
        for n in ok), 5.0)
    assert second.get_subscription_count() >= 2


@pytest.mark.ros
def test_an_exception_in_a_step_is_caught_counted_and_the_node_goes_on(ros) -> None:
    rig = Rig(ros)
    rig.good(0)
    real_step, real_update = rig.ctl.core.step, rig.obs.core.update

    def boom(*args, **kwargs):
        raise OverflowError('injected')

    rig.ctl.core.step = boom
    rig.obs.core.update = boom
    rig.send(rig.states, state(MS), lambda: rig.ctl.diagnostics.callback_errors >= 1
             and rig.obs.diagnostics.callback_errors >= 1)
    rig.ctl.core.step, rig.obs.core.update = real_step, real_update
    rig.good(2 * MS)  # both nodes still answer
    names = ('fara_controller: law', 'fara_observer: estimate')
    assert ros.spin_until(lambda: all(
        n in rig.status and rig.values(n).get('callback_errors') == '1' for n in names), 5.0)


MALFORMED_BYTES = b'\x00\x01\x00\x00' + b'\xff' * 8  # little-endian CDR, no message of any type


@pytest.mark.ros
def test_bytes_of_no_message_are_dropped_as_malformed_not_taken_for_a_fault(ros) -> None:
    """Raw subscriptions: bytes that are no JointState / Float64MultiArray are counted as
    ``malformed`` drops; the observer is not re-initialised (no callback error) and both nodes
    answer the next valid state."""
    rig = Rig(ros, estimates=True)
    rig.good(0)
    last_ns = rig.obs.core.last_ns
    rig.send(rig.states, MALFORMED_BYTES,
             lambda: rig.obs.core.dropped.get('state_malformed') == 1
             and rig.ctl.core.dropped.get('state_malformed') == 1)
    rig.send(rig.estimates_pub, MALFORMED_BYTES,
             lambda: rig.ctl.core.dropped.get('estimate_malformed') == 1)
    rig.send(rig.commands_pub, MALFORMED_BYTES,
             lambda: rig.obs.core.dropped.get('command_malformed') == 1)
    assert rig.obs.core.last_ns == last_ns  # not restarted
    rig.good(MS)
    assert rig.obs.core.estimates == 2 and rig.obs.diagnostics.callback_errors == 0


@pytest.mark.ros
def test_a_bad_clock_message_is_dropped_and_the_clock_goes_on(ros) -> None:
    """/clock read raw (use_sim_time): bytes of no Clock and a negative time are dropped and
    counted (``clock_dropped`` in /diagnostics); the node keeps its clock and takes the next
    good one."""
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    from fara_common.cdr import clock_bytes

    obs = ros.add(ObserverNode(context=ros.context,
                               parameter_overrides=[Parameter('use_sim_time', value=True)]))
    pub = ros.node('clock_outside').create_publisher(Clock, '/clock', 10)
    assert ros.spin_until(lambda: pub.get_subscription_count() >= 1, 10.0)
    pub.publish(clock_bytes(5 * MS))
    assert ros.spin_until(lambda: obs.get_clock().now().nanoseconds == 5 * MS, 5.0)
    source = obs._clock_source
    pub.publish(MALFORMED_BYTES[:6])  # too short for a Clock: rclpy's fallback refuses it
    assert ros.spin_until(lambda: source.dropped == 1, 5.0)  # (the subscription keeps one)
    pub.publish(b'\x00\x01\x00\x00' + (-1).to_bytes(4, 'little', signed=True) + bytes(4))
    assert ros.spin_until(lambda: source.dropped == 2, 5.0)
    assert obs.get_clock().now().nanoseconds == 5 * MS
    pub.publish(clock_bytes(7 * MS))
    assert ros.spin_until(lambda: obs.get_clock().now().nanoseconds == 7 * MS, 5.0)


@pytest.mark.ros
def test_an_oversized_message_is_dropped_before_it_is_read(ros) -> None:
    """Three JointStates of 10^6 names stopped the observer and the controller answering for
    ~5 s while they read them. One over MAX_MESSAGE_BYTES is dropped unread, counted per
    reason and shown in /diagnostics, and the next valid state is answered."""
    from fara_common.joints import MAX_MESSAGE_BYTES

    rig = Rig(ros, estimates=True)
    rig.good(0)
    names = [f'joint{i}' for i in range(MAX_MESSAGE_BYTES // 8)]  # > MAX_MESSAGE_BYTES
    huge = state(MS, names=names, position=[0.0] * len(names), velocity=[0.0] * len(names),
                 effort=[])
    for n in (1, 2, 3):  # one at a time: the nodes keep the newest only (depth 1)
        rig.send(rig.states, huge, lambda n=n: rig.ctl.core.dropped.get('state_too_large') == n
                 and rig.obs.core.dropped.get('state_too_large') == n)
    rig.send(rig.estimates_pub, huge, lambda: rig.ctl.core.dropped.get('estimate_too_large'))
    rig.send(rig.commands_pub, Float64MultiArray(data=[0.0] * (MAX_MESSAGE_BYTES // 8 + 1)),
             lambda: rig.obs.core.dropped.get('command_too_large'))
    rig.good(2 * MS)
    assert ros.spin_until(lambda: all(
        n in rig.status and 'state_too_large=3' in rig.values(n)['dropped_messages']
        for n in ('fara_controller: law', 'fara_observer: estimate')), 5.0), rig.status
