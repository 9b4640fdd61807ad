"""The plant node alone: command checks, lockstep and realtime timeouts, publish rate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ros_support import StateCollector, stamp_ns, watch_diagnostics
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from fara_common.model.robot import RobotModel
from fara_common.ros import qos
from fara_common.ros.ros_params import to_overrides
from fara_sim.nodes.plant_node import PlantNode
from fara_sim.plant.safety import safe_torque

DT_NS = 1_000_000


def plant_diagnostics(node):
    """The latest values of fara_plant's /diagnostics status, kept up to date."""
    return watch_diagnostics(node, 'fara_plant: loop')


@pytest.mark.ros
def test_lockstep_rejects_bad_commands_without_stepping_and_reports_timeouts(ros):
    """A fara controller answers every state it receives with the next command of a script:
    a rejected command never advances the lockstep plant, which re-publishes the state after
    its timeout until a valid command comes. One of 72 kB (over MAX_MESSAGE_BYTES) is rejected
    unread."""
    probe = ros.node('fara_controller')  # a fara controller's name: the plant follows it
    states = StateCollector(probe, 'joint_states')
    diag = plant_diagnostics(probe)
    pub = probe.create_publisher(Float64MultiArray, 'effort_controller/commands', qos.STATE_QOS)
    script = [[1.0, 2.0, 3.0], [math.nan, 0.0, 0.0], [0.0, math.inf, 0.0], [1.0, 2.0],
              [0.0, 0.0, -math.inf, 0.0], [1.0, 2.0, 3.0] + [0.0] * 9000, [4.0, 5.0, 6.0]]
    answers: list[int] = []

    def on_state(msg: JointState) -> None:  # every state received gets the next command
        if len(answers) < len(script):
            answers.append(stamp_ns(msg.header.stamp) // DT_NS)
            pub.publish(Float64MultiArray(data=script[len(answers) - 1]))

    probe.create_subscription(JointState, 'joint_states', on_state, qos.STATE_QOS)
    latched: list[str] = []
    ros.node('late_joiner').create_subscription(
        String, 'robot_description', lambda msg: latched.append(msg.data), qos.LATCHED_QOS
    )
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'lockstep', 'command_timeout_s': 0.05})))

    assert ros.spin_until(lambda: len(answers) == len(script) and states.count() >= 3
                          and plant.core.timeouts >= 6, 15.0)
    # state 0 -> [1, 2, 3] -> state 1; the five rejected ones leave the plant at state 1
    # (re-published after each timeout), then [4, 5, 6] -> state 2
    assert answers == [0, 1, 1, 1, 1, 1, 1]
    assert states.stamps()[:3] == [0, DT_NS, 2 * DT_NS] and plant.core.plant.step_count == 2
    np.testing.assert_array_equal(states.field(2, states.stamps()[:3]),
                                  [[0, 0, 0], [1, 2, 3], [4, 5, 6]])
    assert plant.core.rejected_commands == 5
    assert ros.spin_until(lambda: diag.get('rejected_commands') == '5'
                          and int(diag.get('timeouts', '0')) >= 6, 5.0)
    assert diag['mode'] == 'lockstep'
    assert states.received > 3 + 5  # the waiting state re-published, not hung on silently
    assert latched and '<robot' in latched[0]


@pytest.mark.ros
def test_lockstep_takes_no_command_while_a_foreign_publisher_is_matched(ros):
    """A node that is not a fara controller on the command topic (``ros2 topic pub``): while
    it is matched no command moves the lockstep plant, not even the controller's; it counts as
    a foreign command publisher (ERROR) even once it has gone."""
    ctl = ros.node('fara_controller')
    status = plant_status(ctl)
    pub = ctl.create_publisher(Float64MultiArray, 'effort_controller/commands', qos.STATE_QOS)
    states = StateCollector(ctl, 'joint_states')
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'lockstep', 'command_timeout_s': 3600.0})))
    assert ros.spin_until(lambda: plant.core.lockstep.started, 10.0)
    pub.publish(Float64MultiArray(data=[1.0, 1.0, 1.0]))
    assert ros.spin_until(lambda: plant.core.plant.step_count == 1, 5.0)
    intruder = ros.node('teleop')
    bad = intruder.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                    qos.STATE_QOS)
    assert ros.spin_until(lambda: plant.core.sources.contested, 5.0)
    bad.publish(Float64MultiArray(data=[0.0, 0.0, 0.0]))
    assert ros.spin_until(lambda: plant.core.lockstep.contested_commands == 1, 5.0)
    pub.publish(Float64MultiArray(data=[2.0, 2.0, 2.0]))  # (depth 1: one at a time)
    assert ros.spin_until(lambda: plant.core.lockstep.contested_commands == 2, 5.0)
    assert plant.core.plant.step_count == 1 and plant.core.sources.foreign == 1
    assert ros.spin_until(lambda: status.get('level') == b'\x02'
                          and 'not fara controllers' in status['message'], 5.0)
    intruder.destroy_publisher(bad)
    assert ros.spin_until(lambda: not plant.core.sources.contested, 5.0)
    pub.publish(Float64MultiArray(data=[3.0, 3.0, 3.0]))
    assert ros.spin_until(lambda: plant.core.plant.step_count == 2, 5.0)
    np.testing.assert_array_equal(states.field(2, [2 * DT_NS]), [[3.0, 3.0, 3.0]])
    assert status['values']['foreign_command_publishers'] == '1'  # counted, gone or not


@pytest.mark.ros
def test_realtime_timeout_applies_safe_torque(ros):
    probe = ros.node('fake_controller')
    states = StateCollector(probe, 'joint_states')
    diag = plant_diagnostics(probe)
    pub = probe.create_publisher(Float64MultiArray, 'effort_controller/commands', qos.STATE_QOS)
    command = Float64MultiArray(data=[10.0, 20.0, 5.0])
    sending = [True]
    probe.create_timer(0.005, lambda: sending[0] and pub.publish(command))
    damping = [4.0, 3.0, 2.0]
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'realtime', 'command_timeout_s': 0.4, 'safe_damping_nms': damping})))

    ros.spin_for(0.3)
    commanded = states.stamps()
    assert plant.core.timeouts == 0 and not plant.core.timed_out
    sending[0] = False
    assert ros.spin_until(lambda: plant.core.timed_out, 5.0)
    assert plant.core.timeouts == 1
    assert ros.spin_until(lambda: diag.get('safe_torque_active') == 'True', 2.0)
    assert diag['timeouts'] == '1' and diag['mode'] == 'realtime'

    # while commanded the plant holds the command; afterwards G_c(q) - D qd at the previous
    # state (the torque over [t_(k-1), t_k] is computed from state k-1)

    def pairs_after_timeout() -> list[int]:
        late = [ns for ns in states.stamps() if ns > commanded[-1] + 450 * DT_NS]
        return [ns for ns in late if ns - DT_NS in states.by_ns]

    assert ros.spin_until(lambda: len(pairs_after_timeout()) > 50, 5.0)
    pairs = pairs_after_timeout()
    model, limits = RobotModel(), plant.core.plant.torque_limits_nm
    for ns in pairs:
        q, qd, _ = states.by_ns[ns - DT_NS]
        np.testing.assert_allclose(
            states.by_ns[ns][2], safe_torque(model, q, qd, damping, limits), rtol=0, atol=1e-9
        )
    held = [ns for ns in commanded if ns > commanded[0] + 100 * DT_NS]
    np.testing.assert_array_equal(states.field(2, held), [command.data] * len(held))

    sending[0] = True  # commands are back: the safe torque is left
    assert ros.spin_until(lambda: not plant.core.timed_out, 2.0)
    assert ros.spin_until(lambda: diag.get('safe_torque_active') == 'False', 2.0)


@pytest.mark.ros
def test_realtime_steps_once_per_period_or_gives_the_period_up(ros):
    """Each period of wall time is either one plant step or given up (stretched), never made up
    by extra steps; what a subscriber gets is k dt apart. (How many periods the plant gets on
    this shared machine is the benchmark's business, not a test's.)"""
    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'realtime', 'publish_truth': False})))
    loop = plant._loop

    def sample() -> tuple[int, int, int]:  # the loop's own view: start of its last tick
        with plant._lock:
            return loop.last_tick_ns, plant.core.plant.step_count, loop.stretched_ns

    ros.spin_for(0.3)
    start_stamps = set(states.by_ns)
    t0, k0, s0 = sample()
    ros.spin_for(1.0)
    t1, k1, s1 = sample()
    periods = (t1 - t0) / DT_NS
    stepped, given_up = k1 - k0, (s1 - s0) / DT_NS
    print(f'realtime: {stepped} steps and {given_up:.0f} periods given up in {periods:.0f}')
    assert stepped > 0 and stepped <= periods + 2
    assert abs(stepped + given_up - periods) <= 3
    new = sorted(set(states.by_ns) - start_stamps)
    assert len(new) > 10
    steps = np.diff(new)
    assert (steps % DT_NS == 0).all()


def plant_status(node):
    """The latest fara_plant status (level, message, values) on /diagnostics, kept current."""
    from diagnostic_msgs.msg import DiagnosticArray

    latest: dict[str, object] = {}

    def on_diag(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == 'fara_plant: loop':
                latest.update(level=status.level, message=status.message,
                              hardware_id=status.hardware_id,
                              values={kv.key: kv.value for kv in status.values})
                levels.append(status.level)
                messages.append(status.message)

    levels: list[bytes] = []
    messages: list[str] = []
    latest['levels'], latest['messages'] = levels, messages
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    return latest


@pytest.mark.ros
def test_realtime_stall_stretches_simulated_time_instead_of_jumping(ros):
    """A 60 ms stall of the loop: the stamps stay dt apart (no open-loop catch-up, no jump), the
    lost time is counted and reported as WARN."""
    import time as _time

    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    status = plant_status(probe)
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'realtime', 'publish_truth': False})))
    start_ns = _time.monotonic_ns()
    ros.spin_for(0.3)
    real = plant.core.realtime_torque
    stalled = []

    def stall_once():
        if not stalled:
            stalled.append(_time.monotonic_ns())
            _time.sleep(0.06)
        return real()

    plant.core.realtime_torque = stall_once
    assert ros.spin_until(lambda: bool(stalled) and plant._loop.stretches >= 1, 5.0)
    ros.spin_for(0.3)
    stamps = np.array(states.stamps())
    assert stamps.size > 300
    # every stamp the probe got is on the k dt grid (a loaded probe may miss some states)
    steps = np.diff(stamps)
    assert (steps % DT_NS == 0).all()
    assert plant._loop.stretched_ns >= 40 * DT_NS
    # the stalled time was not made up by a burst of steps: the simulated time lags the wall
    assert plant.core.plant.time_ns <= _time.monotonic_ns() - start_ns - 50 * DT_NS
    assert ros.spin_until(
        lambda: any('fell behind' in msg for msg in status.get('messages', [])), 2.0)
    assert int(status['values']['stretches']) >= 1
    assert float(status['values']['stretched_s']) >= 0.04
    assert status['hardware_id'] == 'fara_at2_sim'


@pytest.mark.ros
def test_realtime_loop_fault_ends_the_node_loudly(ros):
    from fara_sim.pacing import LoopFault

    probe = ros.node('probe')
    states = StateCollector(probe, 'joint_states')
    plant = ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'realtime', 'publish_truth': False})))
    assert ros.spin_until(lambda: states.count() > 50, 5.0)

    def fault():
        raise RuntimeError('injected fault')

    plant.core.realtime_torque = fault
    with pytest.raises(LoopFault, match='realtime loop died: RuntimeError: injected fault'):
        ros.spin_for(3.0)
    assert not plant._loop.running


@pytest.mark.ros
def test_realtime_loop_fault_ends_the_process_with_status_1(ros):
    """The executable, with a fault injected into its loop: exit status 1 and the reason."""
    import os
    import subprocess
    import sys

    states = StateCollector(ros.node('probe'), 'joint_states')
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
    inject = (
        'import sys\n'
        'from fara_sim import core as plant_core\n'
        'real = plant_core.PlantCore.realtime_torque\n'
        'calls = [0]\n'
        'def faulty(self):\n'
        '    calls[0] += 1\n'
        '    if calls[0] > 300:\n'
        '        raise OverflowError("injected fault")\n'
        '    return real(self)\n'
        'plant_core.PlantCore.realtime_torque = faulty\n'
        'from fara_sim.nodes.plant_node import main\n'
        'main(sys.argv)\n'
    )
    proc = subprocess.Popen(
        [sys.executable, '-c', inject, '--ros-args', '-p', 'mode:=realtime'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert ros.spin_until(lambda: states.count() > 50 or proc.poll() is not None, 30.0)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, out
    assert 'fara_plant: realtime loop died: OverflowError: injected fault' in out


@pytest.mark.ros
def test_second_command_publisher_is_an_error(ros):
    """Two fara controllers publishing at once (two active laws) is an ERROR while it lasts."""
    probe = ros.node('fara_controller')
    other = ros.node('fara_smc')
    status = plant_status(probe)
    pub_a = probe.create_publisher(Float64MultiArray, 'effort_controller/commands', qos.STATE_QOS)
    ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides(
        {'mode': 'realtime', 'publish_truth': False})))
    command = Float64MultiArray(data=[0.0, 0.0, 0.0])
    probe.create_timer(0.002, lambda: pub_a.publish(command))
    assert ros.spin_until(lambda: status.get('values', {}).get('command_publishers') == '1', 5.0)
    assert status['level'] != b'\x02'
    pub_b = other.create_publisher(Float64MultiArray, 'effort_controller/commands', qos.STATE_QOS)
    assert ros.spin_until(lambda: status['values'].get('command_publishers') == '2', 5.0)
    assert status['level'] == b'\x02' and 'publishers on the command topic' in status['message']
    other.destroy_publisher(pub_b)
    assert ros.spin_until(lambda: status['values'].get('command_publishers') == '1', 5.0)
    assert status['values']['foreign_command_publishers'] == '0'
