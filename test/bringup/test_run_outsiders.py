"""Other ROS systems on a run's domain: a one-shot foreign command makes a lockstep run fail
(and its bag FLAGGED), viewers do not hold a lockstep run up or stand in for its recorder, and
a realtime run that lost part of its bag or its controller does not report success."""

from __future__ import annotations

import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import pytest
from test_run import check_bag_matches_offline
from test_run_signals import children_of

from fara_bringup.bringup import RunError, RunRequest, run
from process_output import Output

FARA = Path(sys.executable).with_name('fara')

ONE_SHOT = '''
import sys, time
import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
rclpy.init(domain_id=int(sys.argv[1]))
node = Node('one_shot')  # like `ros2 topic pub --once`: not a fara controller
ticks = []
node.create_subscription(Clock, '/clock', ticks.append, 10)
end = time.monotonic() + 120
while len(ticks) < 20 and time.monotonic() < end:  # the lockstep run is stepping
    rclpy.spin_once(node, timeout_sec=0.05)
pub = node.create_publisher(Float64MultiArray, '/effort_controller/commands', 10)
while pub.get_subscription_count() < 1 and time.monotonic() < end:
    time.sleep(0.001)
pub.publish(Float64MultiArray(data=[0.0, 0.0, 0.0]))
time.sleep(0.2)
node.destroy_node()
rclpy.shutdown()
print('sent', flush=True)
'''


@pytest.mark.ros
def test_one_foreign_command_mid_run_fails_the_lockstep_run_and_flags_its_bag(
        ros, tmp_path: Path) -> None:
    """A node that is not a fara controller sends one valid command 0.2 s of simulated time
    into a 10 s lockstep run and leaves: `fara run` exits 2 with one line naming it, and
    `fara analyze` of what was recorded FLAGS the bag (the plant's and the recorder's own
    accounts: the foreign publisher was matched however short-lived)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
    bag = tmp_path / 'run'
    shot = subprocess.Popen([sys.executable, '-c', ONE_SHOT, str(ros.domain_id)], env=env,
                            stdout=subprocess.PIPE, text=True)
    try:
        proc = subprocess.run([str(FARA), 'run', '--duration', '10', '--bag', str(bag)],
                              capture_output=True, text=True, timeout=300, env=env)
    finally:
        out, _ = shot.communicate(timeout=60)
    assert 'sent' in out
    assert proc.returncode == 2, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith('fara run: error: another ROS system publishes'), last
    assert 'effort_controller/commands' in last
    analyzed = subprocess.run([str(FARA), 'analyze', str(bag), '--window', '0'],
                              capture_output=True, text=True, timeout=120, env=env)
    assert 'FLAGGED' in analyzed.stderr and 'not fara controllers' in analyzed.stderr


@pytest.mark.ros
def test_two_viewers_neither_hold_up_nor_stand_in_for_the_run_s_own_nodes(
        ros, tmp_path: Path) -> None:
    """Two outside /joint_states subscribers (an RViz and a Foxglove bridge) already fill the
    old subscriber count before the recorder subscribes; the plant waits for the run's gate by
    name, so every step is in the bag and it is the offline trajectory."""
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    seen = []
    for name in ('rviz', 'foxglove_bridge'):
        ros.add(Node(name, context=ros.context)).create_subscription(
            JointState, '/joint_states', seen.append, 10)
    ros.spin_in_thread()
    bag = tmp_path / 'proposed'
    run(RunRequest('proposed', 'lockstep', 0.3, bag, domain_id=ros.domain_id))
    check_bag_matches_offline(bag, 'proposed', 0.3)
    assert seen  # the viewers saw the run


def _descendant(pid: int, name: str, timeout_s: float = 60.0) -> int:
    """The pid of a (grand)child of ``pid`` whose command line names ``name``."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        todo, found = [pid], []
        while todo:
            for child in children_of(todo.pop()):
                cmd = Path(f'/proc/{child}/cmdline').read_bytes().split(b'\0')
                if any(part.endswith(name.encode()) for part in cmd):
                    found.append(child)
                todo.append(child)
        if found:
            return found[0]
        time.sleep(0.05)
    raise AssertionError(f'no process {name} under {pid}')


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('node, pause_s, expect', [
    # beyond the publishers' 5000-sample history: states lost, or (a reliable writer blocks on a
    # full history) the plant held up too, and nothing recorded for the pause
    ('fara_recorder', 7.0, 'states lost|nothing recorded for|messages lost'),
    # a stopped reader holds its writers up too (Fast DDS): unanswered states, or none at all
    ('fara_controller', 1.0, 'unanswered|nothing recorded for|safe torque'),
])
def test_a_realtime_run_that_lost_states_or_its_controller_fails(
        ros, tmp_path: Path, node: str, pause_s: float, expect: str) -> None:
    """SIGSTOP of the recorder (longer than the publishers keep their samples) or of the
    controller, SIGCONT after ``pause_s``, in a realtime run of the node processes: `fara run`
    exits 2 naming what the bag lacks, and `fara analyze` FLAGS the bag."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
    bag = tmp_path / 'rt'
    proc = subprocess.Popen([str(FARA), 'run', '--mode', 'realtime', '--duration',
                             str(pause_s + 5.0), '--bag', str(bag), '--processes'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        err_lines = Output(proc.stderr)
        target = _descendant(proc.pid, node)
        # the controller answers: the run is under way (the progress line says so)
        assert err_lines.wait_for(r' s wall', 120.0), err_lines.lines
        time.sleep(1.0)
        os.kill(target, signal.SIGSTOP)
        time.sleep(pause_s)
        os.kill(target, signal.SIGCONT)
        proc.wait(timeout=300)
        err = err_lines.text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 2, err
    last = err.strip().splitlines()[-1]
    assert last.startswith('fara run: error: the bag') and re.search(expect, last), last
    analyzed = subprocess.run([str(FARA), 'analyze', str(bag), '--window', '0'],
                              capture_output=True, text=True, timeout=120, env=env)
    assert 'FLAGGED' in analyzed.stderr and re.search(expect, analyzed.stderr), analyzed.stderr


def test_realtime_simulated_time_is_the_plant_s_not_the_wall_s() -> None:
    """A realtime run's simulated time is what the plant reached (its steps), which is less
    than the wall time when it fell behind; the process monitor takes it from the states it
    saw (the run's mode says which reading), the in-process run from the plant."""
    from types import SimpleNamespace

    from fara_bringup.bringup.in_process import InProcess
    from fara_bringup.bringup.processes import ProcessWatch

    watch = ProcessWatch.__new__(ProcessWatch)
    watch.dt_ns, watch.first_ns = 1_000_000, 1_797_000_000_000_000_000  # a wall-clock stamp
    watch.last_ns = watch.first_ns + 11_800_000_000
    watch.mode, watch.plant = 'realtime', {'steps': 15000}  # its count from before the run too
    assert watch.sim_ns() == 11_800_000_000  # 11.8 s between the states seen: the run's
    watch.first_ns, watch.last_ns = 0, 5_000_000
    watch.mode, watch.plant = 'lockstep', {'steps': 5}
    assert watch.sim_ns() == 5_000_000  # lockstep: the state's stamp is simulated time
    plant = SimpleNamespace(core=SimpleNamespace(plant=SimpleNamespace(time_ns=12_800_000_000),
                                                is_lockstep=False), loop_started=True)
    assert InProcess(SimpleNamespace(spin=lambda: None), plant, {}).sim_ns() == 12_800_000_000
    plant.loop_started = False  # realtime before the gate opened: no simulated time yet
    assert InProcess(SimpleNamespace(spin=lambda: None), plant, {}).sim_ns() is None


def test_a_realtime_run_s_time_starts_with_the_plant_s_first_state() -> None:
    """The plant's loop starts once the gate opens; the wall time before that is not the run's
    (it was counted: a 2 s realtime run lasted 2 s from the gate on, and its real-time factor
    counted the wait as time the plant gave up)."""
    from types import SimpleNamespace

    from fara_bringup.bringup.supervise import Run, Spinner, supervise
    from fara_common.ros.signals import StopRequest

    class Plant(Spinner):
        """No state for the first 0.5 s, then the simulated time keeps up with the wall."""

        def __init__(self) -> None:
            self.begin = time.monotonic()
            self.first: float | None = None

        def spin(self) -> None:
            time.sleep(0.01)

        def sim_ns(self) -> int | None:
            now = time.monotonic()
            if now - self.begin < 0.5:
                return None
            self.first = self.first or now
            return round((now - self.first) * 1e9)

    foreign = SimpleNamespace(check=lambda every_s=0.0: None, settle=lambda spin, stop: None)
    plant = Plant()
    sim_s, wall_s = supervise(Run(RunRequest('proposed', 'realtime', 0.3, None), StopRequest()),
                              plant, foreign)
    assert plant.first is not None and sim_s >= 0.3 - 0.05  # the loop ran its 0.3 s
    assert 0.3 <= wall_s < time.monotonic() - plant.begin - 0.4  # from its first state on


def test_a_run_stopped_before_its_first_step_removes_only_what_it_made(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`fara run --bag X/new/a` creates X/new; a file another program puts into X/new while
    the run starts, and a finished bag X/new/b, survive a run that fails before its first
    step: only the directories it created that are still empty go."""
    from fara_bringup.bringup import in_process

    top = tmp_path / 'X'
    top.mkdir()
    bag = top / 'new' / 'a'

    def fails_early(state):
        (top / 'new' / 'user.txt').write_text('mine')
        (top / 'new' / 'b').mkdir()
        (top / 'new' / 'b' / 'metadata.yaml').write_text('another run')
        state.req.bag.mkdir()
        (state.req.bag / 'a_0.mcap').write_bytes(b'')
        raise RunError('the nodes did not connect')

    monkeypatch.setattr(in_process, 'run_in_process', fails_early)
    with pytest.raises(RunError):
        run(RunRequest('proposed', 'lockstep', 0.3, bag))
    assert not bag.exists()  # the run's own bag directory: its files only
    assert (top / 'new' / 'user.txt').read_text() == 'mine'
    assert (top / 'new' / 'b' / 'metadata.yaml').is_file()
    # with nothing else in them, the parents it made go too
    bag2 = top / 'other' / 'deep' / 'a'

    def fails(state):
        raise RunError('no')

    monkeypatch.setattr(in_process, 'run_in_process', fails)
    with pytest.raises(RunError):
        run(RunRequest('proposed', 'lockstep', 0.3, bag2))
    assert not (top / 'other').exists() and top.is_dir()
