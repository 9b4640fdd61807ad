"""``fara run`` does not report success with a bag that is not one run of one system, nor with
a lockstep bag that lost part of the run."""

from __future__ import annotations

import json
from pathlib import Path
import re

import numpy as np
import pytest

from bag_support import _writer
from bag_writer import command_rows, joint_state_rows
from fara_analysis.integrity import bag_problems, lockstep_gaps
from fara_bringup.bringup import RunError, RunOutcome, RunRequest, run
from fara_common.contract import COMMANDS
from ros_harness import RosHarness as Ros

COMMAND_TOPIC = COMMANDS.name

STAMPED = ['/joint_states', '/disturbance_estimate', '/reference']


def lockstep_bag(path: Path, steps: int, lost: dict[str, int],
                 extra_commands: int = 0) -> Path:
    """A lockstep bag of states 0..steps (1 ms) whose topic t lacks its first ``lost[t]``
    messages (a subscription matched late), a command per reference (plus ``extra_commands``,
    a foreign publisher's)."""
    stamp = np.arange(steps + 1, dtype=np.int64) * 1_000_000
    z = np.zeros((steps + 1, 3))
    rows = joint_state_rows(stamp, z, z, z)
    cmd = command_rows(z)
    w, conns = _writer(path, [*STAMPED, COMMAND_TOPIC])
    for k in range(steps + 1):
        for topic in STAMPED:
            if k >= lost.get(topic, 0):
                w.write(conns[topic], 10**18 + k, rows[k].tobytes())
        if k >= lost.get(COMMAND_TOPIC, 0):
            w.write(conns[COMMAND_TOPIC], 10**18 + k, cmd[k].tobytes())
    for k in range(extra_commands):
        w.write(conns[COMMAND_TOPIC], 10**18 + steps + 1 + k, cmd[0].tobytes())
    w.close()
    return path


TOPICS = {*STAMPED, COMMAND_TOPIC}


def test_a_lockstep_bag_that_lost_its_start_is_flagged(tmp_path: Path) -> None:
    def gaps(bag: Path, steps: int, topics=TOPICS) -> list[str]:
        return bag_problems(bag, 'lockstep', 1_000_000, steps, topics)

    assert gaps(lockstep_bag(tmp_path / 'full', 300, {}), 300) == []
    bag = lockstep_bag(tmp_path / 'lost', 300, {'/disturbance_estimate': 89, '/reference': 1,
                                                COMMAND_TOPIC: 5})
    assert gaps(bag, 300) == [
        '/disturbance_estimate: 89 of the 301 steps missing (first: step 0, t = 0.000 s)',
        '/reference: 1 of the 301 steps missing (first: step 0, t = 0.000 s)',
        f'{COMMAND_TOPIC}: 296 commands for 300 references (one each per state acted on)']
    # a topic the recorder does not record is not asked for
    assert gaps(bag, 300, {'/joint_states'}) == []
    # the final state is part of the run
    assert gaps(lockstep_bag(tmp_path / 'full2', 299, {}), 300)[0] == \
        '/joint_states: 1 of the 301 steps missing (first: step 300, t = 0.300 s)'


def test_one_command_more_than_the_states_acted_on_is_flagged(tmp_path: Path) -> None:
    """A foreign `[0, 0, 0]` that reached the recorder: every step is there, but one command
    too many (the count is checked both ways, not only `fewer than`)."""
    bag = lockstep_bag(tmp_path / 'one_more', 300, {}, extra_commands=1)
    assert bag_problems(bag, 'lockstep', 1_000_000, 300, TOPICS) == [
        f'{COMMAND_TOPIC}: 302 commands for 301 references (one each per state acted on)']


def test_stamps_of_no_step_of_the_run_are_flagged() -> None:
    stamps = {'/joint_states': np.array([0, 1_000_000, 1_500_000, 2_000_000])}
    assert lockstep_gaps(stamps, {}, 2, 1_000_000) == [
        '/joint_states: 1 stamps that are no step of this run (first: t = 0.001500 s)']


def test_fara_run_fails_on_a_lockstep_bag_that_lost_its_start(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The run itself is replaced by one that leaves such a bag: ``run`` raises, not success."""
    from fara_bringup.bringup import processes

    def lossy(state):
        state.started = True
        lockstep_bag(state.req.bag, 300, {'/disturbance_estimate': 563})
        return RunOutcome(state.req.bag, 'lockstep', 0.3, 1.0, {})

    monkeypatch.setattr(processes, 'run_processes', lossy)
    with pytest.raises(RunError, match='/disturbance_estimate: 301 of the 301 steps missing'):
        run(RunRequest('proposed', 'lockstep', 0.3, tmp_path / 'bag'), processes=True)


@pytest.mark.ros
def test_a_second_joint_states_publisher_fails_the_run(ros: Ros, tmp_path: Path) -> None:
    """An outside node offers /joint_states on the run's domain (a second plant): the recorder
    sees two publishers, and the run fails (or is refused) naming the topic."""
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    intruder = ros.add(Node('second_plant', context=ros.context))
    intruder.create_publisher(JointState, '/joint_states', 10)
    ros.spin_in_thread()
    with pytest.raises(RunError, match='/joint_states'):
        run(RunRequest('proposed', 'lockstep', 0.3, tmp_path / 'bag', domain_id=ros.domain_id))


class _Info:
    def __init__(self, node_name: str) -> None:
        self.node_name = node_name


class _Graph:
    """The ROS graph as a monitor node sees it: publishers by topic."""

    def __init__(self, publishers: dict[str, list[str]]) -> None:
        self.publishers = publishers

    def get_publishers_info_by_topic(self, topic: str) -> list[_Info]:
        return [_Info(n) for n in self.publishers.get(topic, [])]

    def resolve_topic_name(self, topic: str) -> str:  # the root namespace
        return topic if topic.startswith('/') else f'/{topic}'


def test_standby_controllers_hide_no_foreign_controller() -> None:
    """``--processes --standby smc,nftsmc``: the standby nodes hold no command publisher, so a
    foreign controller's is still found; one of this run's nodes twice (a second system) is
    found too, a node the graph does not know by name yet is left for the next check."""
    from fara_bringup.bringup.graph_watch import ForeignWatch
    from fara_bringup.bringup.request import loop_publishers

    own = loop_publishers(RunRequest('proposed', 'lockstep', 1.0, None, standby=('smc', 'nftsmc')))
    ours = {'/joint_states': ['fara_plant'], '/clock': ['fara_plant'],
            '/disturbance_estimate': ['fara_observer'],
            COMMAND_TOPIC: ['fara_controller']}
    assert ForeignWatch(_Graph(ours), lambda: own).found() == {}
    rogue = dict(ours, **{COMMAND_TOPIC: ['fara_controller', 'my_controller']})
    assert ForeignWatch(_Graph(rogue), lambda: own).found() == {COMMAND_TOPIC: 1}
    two = dict(ours, **{'/joint_states': ['fara_plant', 'fara_plant']})
    assert ForeignWatch(_Graph(two), lambda: own).found() == {'/joint_states': 1}
    switched = dict(ours, **{COMMAND_TOPIC: ['fara_controller', 'fara_smc']})
    assert ForeignWatch(_Graph(switched), lambda: own).found() == {}
    early = dict(ours, **{'/clock': ['fara_plant', '_NODE_NAME_UNKNOWN_']})
    assert ForeignWatch(_Graph(early), lambda: own).found() == {}


def test_the_refusal_before_a_run_names_every_topic_the_other_system_publishes() -> None:
    """Another system's endpoints are discovered one by one (its /clock before its
    /joint_states, say): the probe before the run refuses only once what it sees has settled,
    so the message names both topics, and it does not wait out more than its limit."""
    import time
    from types import SimpleNamespace

    from fara_bringup.bringup import graph_watch
    from fara_bringup.bringup.graph_watch import ForeignWatch

    graph = _Graph({'/clock': ['fara_plant']})
    graph.context = SimpleNamespace(get_domain_id=lambda: 7)
    spins = []

    def spin() -> None:  # the second endpoint is discovered a few spins later
        spins.append(1)
        if len(spins) == 5:
            graph.publishers['/joint_states'] = ['fara_plant']
        time.sleep(0.01)

    stop = SimpleNamespace(check=lambda: None)
    start = time.monotonic()
    with pytest.raises(RunError) as exc:
        ForeignWatch(graph, lambda: {}).probe(spin, stop, duration_s=0.0)
    waited = time.monotonic() - start
    assert '/clock (1 publisher)' in str(exc.value) and '/joint_states (1 publisher)' in str(
        exc.value)
    assert graph_watch.LISTING_SETTLE_S <= waited <= graph_watch.LISTING_LIMIT_S + 0.5


@pytest.mark.ros
def test_stop_loop_stops_the_realtime_plant_and_does_nothing_in_lockstep(ros: Ros) -> None:
    """The bringup stops the plant's loop by name before the other nodes (``stop_loop``): in
    realtime no state is made after it returns; a lockstep plant has no loop to stop."""
    from fara_common.ros.ros_params import to_overrides
    from fara_sim.nodes.plant_node import PlantNode

    lockstep = PlantNode('lockstep_plant', context=ros.context,
                         parameter_overrides=to_overrides({}))
    lockstep.stop_loop()
    lockstep.destroy_node()
    plant = ros.add(PlantNode(context=ros.context,
                              parameter_overrides=to_overrides({'mode': 'realtime'})))
    ros.spin_in_thread()
    assert ros.wait_for(lambda: plant.core.plant.time_ns >= 50_000_000, 30.0)
    plant.stop_loop()
    stopped_ns = plant.core.plant.time_ns
    assert not ros.wait_for(lambda: plant.core.plant.time_ns != stopped_ns, 0.5)
    plant.stop_loop()  # idempotent


def test_a_recorder_that_stood_still_is_named_as_the_cause_not_another_system(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A realtime run whose recorder stood still 20 s: it missed the states of that time, and
    the publishers it lost meanwhile matched it again (more matched than named). The line
    said "another system on this ROS domain? use --isolated"; it names the recorder."""
    from fara_bringup.bringup import processes
    from fara_common.contract import BACKWARDS_KEY, MATCHED_KEY, PUBLISHERS_KEY

    def stalled(state):
        state.started = True
        bag = state.req.bag
        origin, dt = 1_797_000_000_000_000_000, 1_000_000
        ks = np.r_[0:5000, 25000:30001]  # the recorder took nothing between 5 s and 25 s
        stamp = origin + ks.astype(np.int64) * dt
        z = np.zeros((ks.size, 3))
        rows = joint_state_rows(stamp, z, z, z)
        topics = ['/joint_states', '/reference', '/disturbance_estimate']
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        from fara_common.contract import TOPIC_TYPES

        ts = get_typestore(Stores.ROS2_JAZZY)
        w = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
        node = {'/joint_states': '/fara_plant', '/reference': '/fara_controller',
                '/disturbance_estimate': '/fara_observer'}
        w.set_custom_data(PUBLISHERS_KEY, json.dumps(
            {t: [{'node': node[t], 'gid': f'{i:02x}'}] for i, t in enumerate(topics)}))
        w.set_custom_data(MATCHED_KEY, json.dumps({t: 2 for t in topics}))
        w.set_custom_data(BACKWARDS_KEY, json.dumps({}))
        w.open()
        conns = {t: w.add_connection(t, TOPIC_TYPES[t], typestore=ts) for t in topics}
        for i in range(ks.size):
            for t in topics:
                w.write(conns[t], int(stamp[i]) + 100_000, rows[i].tobytes())
        w.close()
        return RunOutcome(bag, 'realtime', 30.0, 30.0, {})

    monkeypatch.setattr(processes, 'run_processes', stalled)
    with pytest.raises(RunError) as err:
        run(RunRequest('proposed', 'realtime', 30.0, tmp_path / 'bag'), processes=True)
    text = str(err.value)
    assert 'another system' not in text and '--isolated' not in text, text
    assert ('/joint_states: nothing recorded for 20.001 s (> 1 s): the recorder stood still (or '
            'lost its publishers) while the plant went on: 20000 states of that time are not '
            'in the bag') in text, text
    assert '/joint_states: 20000 states lost' in text, text
    assert 'publishers match a recorder again when it goes on after standing still' in text


@pytest.mark.ros
@pytest.mark.parametrize('processes', [False, pytest.param(True, marks=pytest.mark.slow)],
                         ids=['in-process', 'processes'])
@pytest.mark.parametrize('stays', [True, False], ids=['stays', 'leaves'])
def test_one_foreign_state_fails_the_run_at_once_naming_its_publisher(
        ros: Ros, tmp_path: Path, processes: bool, stays: bool) -> None:
    """2.5 s into a lockstep run an outside node publishes one /joint_states of stamp
    0 (and stays, or leaves 50 ms later, as ``ros2 topic pub --once`` does, before the graph
    watch's next look): the observer re-initialised on it, dropped every re-sent real state as
    "12.7 s ahead", and the run ended 20 s later on "no new state for 20 s" without naming the
    publisher (one that stayed: "another ROS system already publishes ... /joint_states (1
    publisher)"). Now the run fails at once (the observer's and controller's subscriptions
    matched a second publisher), naming it if the graph ever did, as a foreign command is
    named. (With processes the nodes take some 4 s to stop after that.)"""
    import time

    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    from fara_common.ros import messages as m

    intruder = ros.add(Node('stray_joint_states', context=ros.context))
    sent: list[float] = []
    latest = [0]
    pub: list = []

    def on_state(msg: JointState) -> None:
        latest[0] = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec

    def step() -> None:
        if not pub and latest[0] >= 2_500_000_000:  # beyond max_stamp_jump_s (1 s) from 0
            pub.append(intruder.create_publisher(JointState, '/joint_states', 10))
        elif pub and not sent and pub[0].get_subscription_count() >= 3:  # observer, ctl, rec
            msg = JointState(name=['joint1', 'joint2', 'joint3'], position=[0.0] * 3,
                             velocity=[0.0] * 3, effort=[0.0] * 3)
            m.set_stamp(msg.header.stamp, 0)
            pub[0].publish(msg)
            sent.append(time.monotonic())
        elif sent and not stays and pub[0] is not None and time.monotonic() - sent[0] > 0.05:
            intruder.destroy_publisher(pub[0])
            pub[0] = None

    intruder.create_subscription(JointState, '/joint_states', on_state, qos_profile_sensor_data)
    intruder.create_timer(0.01, step)
    ros.spin_in_thread()
    with pytest.raises(RunError) as err:
        run(RunRequest('proposed', 'lockstep', 60.0, tmp_path / 'bag', domain_id=ros.domain_id),
            processes=processes)
    failed = time.monotonic()
    assert sent, err.value  # the run failed on the state, not before it
    text = str(err.value)
    who = '(/stray_joint_states|1 unnamed)' if not stays else '/stray_joint_states'
    assert re.match(f'another ROS system publishes in ROS domain {ros.domain_id}: {who} on '
                    '/joint_states beside fara_plant', text), text
    print(f"failed {failed - sent[0]:.2f} s after the foreign state")
    assert failed - sent[0] < 10.0, (failed - sent[0], text)  # it was 20 s and more
