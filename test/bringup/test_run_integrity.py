"""``fara run`` does not report success with a bag that is not one run of one system, nor with
a lockstep bag that lost part of the run."""

from __future__ import annotations

from pathlib import Path

from bag_support import Ros, _writer
from bag_writer import command_rows, joint_state_rows
import numpy as np
import pytest

from fara_bringup import bringup
from fara_bringup.analysis.integrity import lockstep_gaps
from fara_bringup.analysis.topics import COMMAND_TOPIC
from fara_bringup.bringup import RunError, RunOutcome, RunRequest, run

STAMPED = ['/joint_states', '/disturbance_estimate', '/reference']


def lockstep_bag(path: Path, steps: int, lost: dict[str, int]) -> Path:
    """A lockstep bag of states 0..steps (1 ms) whose topic t lacks its first ``lost[t]``
    messages (a subscription matched late), commands for states 0..steps-1."""
    stamp = np.arange(steps + 1, dtype=np.int64) * 1_000_000
    z = np.zeros((steps + 1, 3))
    rows = joint_state_rows(stamp, z, z, z)
    cmd = command_rows(z)
    w, conns = _writer(path, [*STAMPED, COMMAND_TOPIC])
    for k in range(steps + 1):
        for topic in STAMPED:
            if k >= lost.get(topic, 0):
                w.write(conns[topic], 10**18 + k, rows[k].tobytes())
        if k < steps and k >= lost.get(COMMAND_TOPIC, 0):
            w.write(conns[COMMAND_TOPIC], 10**18 + k, cmd[k].tobytes())
    w.close()
    return path


def test_a_lockstep_bag_that_lost_its_start_is_flagged(tmp_path: Path) -> None:
    assert lockstep_gaps(lockstep_bag(tmp_path / 'full', 300, {}), 300, 1_000_000) == []
    bag = lockstep_bag(tmp_path / 'lost', 300, {'/disturbance_estimate': 89, '/reference': 1,
                                                COMMAND_TOPIC: 5})
    assert lockstep_gaps(bag, 300, 1_000_000) == [
        '/disturbance_estimate: 89 of the 301 steps missing (first: step 0, t = 0.000 s)',
        '/reference: 1 of the 301 steps missing (first: step 0, t = 0.000 s)',
        f'{COMMAND_TOPIC}: 295 commands, the 300 states 0..N-1 need 300']
    # a topic the recorder does not record is not asked for
    assert lockstep_gaps(bag, 300, 1_000_000, {'/joint_states'}) == []
    # the final state is part of the run
    assert lockstep_gaps(lockstep_bag(tmp_path / 'full2', 299, {}), 300, 1_000_000)[0] == \
        '/joint_states: 1 of the 301 steps missing (first: step 300, t = 0.300 s)'


def test_fara_run_fails_on_a_lockstep_bag_that_lost_its_start(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The run itself is replaced by one that leaves such a bag: ``run`` raises, not success."""
    def lossy(req, progress, stop, started):
        started.value = True
        lockstep_bag(req.bag, 300, {'/disturbance_estimate': 563})
        return RunOutcome(req.bag, 0.3, 1.0, {})

    monkeypatch.setattr(bringup, 'run_processes', lossy)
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


def test_standby_controllers_hide_no_foreign_controller() -> None:
    """``--processes --standby smc,nftsmc``: the standby nodes hold no command publisher, so a
    foreign controller's is still found; one of this run's nodes twice (a second system) is
    found too, a node the graph does not know by name yet is left for the next check."""
    from fara_bringup.bringup import ForeignWatch, loop_publishers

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
