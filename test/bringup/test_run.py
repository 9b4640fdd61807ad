"""``fara run``: the whole suite over ROS 2, recorded, reproduces the offline loop."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from fara_analysis.bag import read_bag
from fara_bringup.bringup import RunError, RunRequest, run
from fara_bringup.cli import main
from fara_bringup.domains import lease_domain
from fara_common.parameters import load_ros_params
from fara_studies.closed_loop import ClosedLoop
from fara_studies.config_files import config_dir
from fara_studies.run_config import load_run_config

_LEASE = lease_domain(), lease_domain()  # held for the test session, freed at exit
DOMAIN = _LEASE[0].domain_id
DOMAIN2 = _LEASE[1].domain_id


def offline(law: str, duration_s: float):
    cfg = load_run_config(law)
    return ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(duration_s)


def check_bag_matches_offline(bag: Path, law: str, duration_s: float) -> None:
    data = read_bag(bag)
    steps = int(round(duration_s * 1000))
    every = list(range(0, steps * 1_000_000 + 1, 1_000_000))  # states 0..N, each once or more
    js = data.joint_states
    stamps, first = np.unique(js.stamp_ns, return_index=True)
    assert stamps.tolist() == every
    # A state seen twice is the plant re-publishing it after a command timeout (a loaded
    # machine): the very same state, never a different one.
    for k in np.flatnonzero(np.diff(js.stamp_ns) == 0):
        assert np.array_equal(js.position[k], js.position[k + 1]), k
    assert data.estimate is not None and data.reference is not None
    assert np.unique(data.estimate.stamp_ns).tolist() == every
    r_stamps, r_first = np.unique(data.reference.stamp_ns, return_index=True)
    assert r_stamps.tolist() == every
    assert data.controller == law
    # /clock: the first state of every clock_period_s window, once (not with every step)
    period_ns = round(load_ros_params(config_dir() / 'plant.yaml')['clock_period_s'] * 1e9)
    assert period_ns > 1_000_000 and period_ns % 1_000_000 == 0  # whole steps of 1 ms
    assert data.clock_ns is not None
    assert data.clock_ns.tolist() == every[::period_ns // 1_000_000]
    ref = offline(law, duration_s)
    n = ref.t_s.size
    assert np.array_equal(js.position[first][:n], ref.q_rad)  # bit-exact
    assert np.array_equal(data.reference.effort[r_first][:n], ref.tau_nm)
    assert len(data.commands) in (n, n + 1)  # a duplicate state is not answered twice


@pytest.mark.ros
def test_in_process_lockstep_run_records_the_offline_trajectory(tmp_path: Path) -> None:
    bag = tmp_path / 'proposed'
    out = run(RunRequest('proposed', 'lockstep', 1.0, bag, domain_id=DOMAIN))
    assert out.sim_time_s == pytest.approx(1.0)
    assert (bag / 'metadata.yaml').is_file()
    assert out.recorded['/joint_states'] >= 1001  # more if the plant re-published a state
    check_bag_matches_offline(bag, 'proposed', 1.0)


@pytest.mark.ros
@pytest.mark.slow
def test_in_process_run_with_the_recorder_as_a_process_records_the_same(tmp_path: Path) -> None:
    bag = tmp_path / 'proposed'
    out = run(RunRequest('proposed', 'lockstep', 1.0, bag, domain_id=DOMAIN,
                         recorder_process=True))
    assert out.recorded['/joint_states'] >= 1001  # from the closed bag's metadata
    check_bag_matches_offline(bag, 'proposed', 1.0)


@pytest.mark.ros
@pytest.mark.slow
def test_processes_lockstep_run_stops_cleanly_and_records_everything(tmp_path: Path) -> None:
    bag = tmp_path / 'smc'
    out = run(RunRequest('smc', 'lockstep', 0.5, bag, domain_id=DOMAIN2), processes=True)
    assert set(out.cpu_s) == {'plant', 'observer', 'controller', 'recorder'}
    check_bag_matches_offline(bag, 'smc', 0.5)


@pytest.mark.ros
@pytest.mark.slow
def test_processes_with_the_observer_and_controller_composed_record_the_same(
        tmp_path: Path) -> None:
    bag = tmp_path / 'smc'
    out = run(RunRequest('smc', 'lockstep', 0.5, bag, domain_id=DOMAIN2, composed=True),
              processes=True)
    assert set(out.cpu_s) == {'plant', 'control', 'recorder'}  # fara_control: one process
    check_bag_matches_offline(bag, 'smc', 0.5)


def test_composed_and_recorder_process_are_refused_where_they_mean_nothing(
        tmp_path: Path, capsys) -> None:
    with pytest.raises(RunError, match='give processes too'):
        run(RunRequest('smc', 'lockstep', 0.5, tmp_path / 'a', composed=True))
    with pytest.raises(RunError, match='recorder is a process already'):
        run(RunRequest('smc', 'lockstep', 0.5, tmp_path / 'b', recorder_process=True),
            processes=True)
    assert main(['run', '--bag', str(tmp_path / 'c'), '--composed']) == 2
    err = capsys.readouterr().err
    assert '--processes' in err and 'Traceback' not in err and len(err.splitlines()) == 1
    assert not any(tmp_path.iterdir())  # nothing created


def test_run_refuses_an_existing_bag(tmp_path: Path, capsys) -> None:
    with pytest.raises(RunError, match='already exists'):
        run(RunRequest('smc', 'lockstep', 0.5, tmp_path))
    assert main(['run', '--bag', str(tmp_path), '--duration', '0.5']) == 2
    err = capsys.readouterr().err
    assert 'already exists' in err and 'Traceback' not in err


def test_run_help_names_the_options() -> None:
    exe = Path(sys.executable).with_name('fara')
    out = subprocess.run([str(exe), 'run', '--help'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    for option in ('--controller', '--mode', '--duration', '--bag', '--processes',
                   '--composed'):
        assert option in out.stdout


@pytest.mark.ros
@pytest.mark.parametrize('processes', [False, pytest.param(True, marks=pytest.mark.slow)],
                         ids=['in-process', 'processes'])
def test_standby_controllers_run_beside_and_change_nothing(tmp_path: Path, processes) -> None:
    """``fara run --standby smc,nftsmc``: the per-law nodes step along in standby, publish no
    command, and the active law's run is the offline loop's to the bit."""
    bag = tmp_path / 'proposed'
    run(RunRequest('proposed', 'lockstep', 0.5, bag, domain_id=DOMAIN2 if processes else DOMAIN,
                   standby=('smc', 'nftsmc')), processes=processes)
    check_bag_matches_offline(bag, 'proposed', 0.5)
    data = read_bag(bag)
    assert len(data.commands) in (501, 502)  # only the active controller's
    statuses = data.diagnostics.raw  # every controller node reported, two in standby
    assert {v.get('activation') for k, v in statuses.items() if 'controller' in v} == {
        'active', 'standby'}
    assert sorted(v['controller'] for v in statuses.values() if 'controller' in v) == [
        'nftsmc', 'proposed', 'smc']


def test_run_refuses_bad_standby_laws(tmp_path: Path) -> None:
    for standby in (('pid',), ('proposed',), ('smc', 'smc')):
        with pytest.raises(RunError, match='standby laws must be distinct'):
            run(RunRequest('proposed', 'lockstep', 0.5, tmp_path / 'b', standby=standby))
    assert not (tmp_path / 'b').exists()


@pytest.mark.ros
@pytest.mark.slow
def test_a_standby_law_switched_to_mid_run_takes_over_with_no_step_lost(tmp_path: Path) -> None:
    """``fara run --standby smc`` in lockstep (2 s); once the run passes 0.5 s simulated,
    ``active`` is set on /fara_smc from outside (as ``ros2 param set`` would): every state is in
    the bag once, the commands are the proposed law's offline ones until the switch and others
    after it, and SMC is the active controller at the end."""
    import threading

    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    node = Node('switcher', context=context)
    seen = {'ns': -1}
    node.create_subscription(JointState, 'joint_states', lambda m: seen.__setitem__(
        'ns', m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), qos_profile_sensor_data)
    client = AsyncParameterClient(node, 'fara_smc')
    done = {'future': None, 'stop': False}

    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def switcher() -> None:
        while not done['stop'] and context.ok():
            executor.spin_once(timeout_sec=0.01)
            if done['future'] is None and seen['ns'] >= 500_000_000:
                done['future'] = client.set_parameters([Parameter('active', value=True)])

    thread = threading.Thread(target=switcher, daemon=True)
    thread.start()
    bag = tmp_path / 'bag'
    try:
        run(RunRequest('proposed', 'lockstep', 2.0, bag, domain_id=DOMAIN, standby=('smc',)))
    finally:
        done['stop'] = True
        thread.join(timeout=10)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert done['future'] is not None and done['future'].done()
    data = read_bag(bag)
    stamps = data.joint_states.stamp_ns
    assert stamps.tolist() == list(range(0, 2_000_000_001, 1_000_000))  # every state, once
    tau = data.reference.effort  # the command of each state, from whichever law made it
    proposed = offline('proposed', 2.0)
    assert np.array_equal(tau[:400], proposed.tau_nm[:400])  # before the switch: proposed
    assert len(data.commands) >= 2000
    assert {v.get('controller') for v in data.diagnostics.raw.values()
            if v.get('activation') == 'active'} == {'smc'}
    assert not np.array_equal(tau[1500:2000], proposed.tau_nm[1500:2000])  # SMC took over


@pytest.mark.parametrize('value', ['abc', '233', '-1', '1.5'])
def test_a_bad_ros_domain_id_is_refused_in_one_line(value: str, tmp_path: Path, capsys,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """``ROS_DOMAIN_ID`` outside 0..232 (no Fast DDS port for it) or not an integer: exit 2 with
    one line, before anything starts (no traceback, no Fast DDS port error, no bag)."""
    monkeypatch.setenv('ROS_DOMAIN_ID', value)
    assert main(['run', '--bag', str(tmp_path / 'b'), '--duration', '0.5']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'Traceback' not in err
    assert f'ROS_DOMAIN_ID must be an integer in 0..232, got {value!r}' in err
    assert not (tmp_path / 'b').exists()


def test_in_process_runs_drop_the_gate_once_the_plant_has_stepped() -> None:
    """The gate subscription only holds the lockstep plant's step 0: the supervisor's spin
    destroys it once the plant's time is past 0, not before, and only once."""
    from types import SimpleNamespace

    from fara_bringup.bringup.in_process import InProcess

    destroyed = []
    gate = SimpleNamespace(destroy_subscription=destroyed.append)
    plant = SimpleNamespace(core=SimpleNamespace(plant=SimpleNamespace(time_ns=0)))
    slices = []
    loop = InProcess(SimpleNamespace(spin=lambda: slices.append(1)), plant, {})
    loop.gate = gate, 'subscription'
    loop.spin()
    assert destroyed == [] and loop.gate is not None  # step 0 not answered yet
    plant.core.plant.time_ns = 1_000_000
    loop.spin()
    loop.spin()
    assert destroyed == ['subscription'] and loop.gate is None
    assert len(slices) == 3  # every spin ran one slice of the executor
