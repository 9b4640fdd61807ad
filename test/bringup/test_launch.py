"""The launch file yields the run of ``fara run``: same nodes, same parameter files, same run
parameters (min_subscribers, stop_after_s, use_sim_time, controller, bag_path), a supervisor
whose exit shuts the launch down.

``launch`` and ``launch_ros`` are not on PyPI, so the description is built against stand-in
modules that record what it asks for (only the names and keywords the real modules take:
``launch.actions.DeclareLaunchArgument/OpaqueFunction/RegisterEventHandler/Shutdown``,
``launch.event_handlers.OnProcessExit(target_action=, on_exit=)``,
``launch_ros.actions.Node(package=, executable=, name=, parameters=, arguments=, output=)``,
checked against launch 3.x and launch_ros sources). Not exercised: a real ``ros2 launch``
(process start, event dispatch, SIGINT escalation).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
import sys
import types
from typing import Any

import pytest

from fara_bringup.bringup import (
    RunError,
    RunRequest,
    control_period_s,
    node_arguments,
    run_parameters,
)
from fara_bringup.bringup.request import gate_readers
from fara_bringup.registry import NODES
from fara_common.contract import GATE_NODE, RUN_WATCH_NODE
from fara_studies.config_files import config_dir

LAUNCH_DIR = Path(__file__).resolve().parents[2] / 'src/fara_bringup/launch'
LAUNCH_FILE = LAUNCH_DIR / 'fara.launch.py'
ROBOT_LAUNCH_FILE = LAUNCH_DIR / 'robot.launch.py'


class Recorded:
    """An action of the stand-in modules: its class name and keywords."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


def _stub_modules(share: Path) -> dict[str, types.ModuleType]:
    def cls(name: str) -> type:
        return type(name, (Recorded,), {})

    class LaunchConfiguration:
        def __init__(self, name: str) -> None:
            self.name = name

        def perform(self, context: dict[str, str]) -> str:
            return context[self.name]

    mods = {n: types.ModuleType(n) for n in (
        'launch', 'launch.actions', 'launch.event_handlers', 'launch.substitutions',
        'launch_ros', 'launch_ros.actions', 'ament_index_python',
        'ament_index_python.packages')}
    mods['launch'].LaunchDescription = cls('LaunchDescription')
    for name in ('DeclareLaunchArgument', 'OpaqueFunction', 'RegisterEventHandler', 'Shutdown'):
        setattr(mods['launch.actions'], name, cls(name))
    mods['launch.event_handlers'].OnProcessExit = cls('OnProcessExit')
    mods['launch.substitutions'].LaunchConfiguration = LaunchConfiguration
    mods['launch_ros.actions'].Node = cls('Node')
    mods['ament_index_python.packages'].get_package_share_directory = (
        lambda package: str(share) if package == 'fara_bringup' else pytest.fail(package))
    return mods


def _describer(monkeypatch, tmp_path: Path, launch_file: Path):
    share = tmp_path / 'share'
    share.mkdir(exist_ok=True)
    if not (share / 'config').exists():
        (share / 'config').symlink_to(config_dir())
    for name, module in _stub_modules(share).items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location(f'fara_{launch_file.stem}', launch_file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)

    def describe(**arguments: str):
        desc = module.generate_launch_description()
        entities = desc.args[0]
        declared = {e.args[0]: e.kwargs['default_value'] for e in entities
                    if type(e).__name__ == 'DeclareLaunchArgument'}
        (opaque,) = [e for e in entities if type(e).__name__ == 'OpaqueFunction']
        context = {**declared, **arguments}
        return declared, opaque.kwargs['function'](context), share / 'config'

    return describe


@pytest.fixture
def launch(monkeypatch, tmp_path: Path):
    """``describe(**arguments)`` -> (declared argument defaults, actions of the run)."""
    return _describer(monkeypatch, tmp_path, LAUNCH_FILE)


@pytest.fixture
def robot_launch(monkeypatch, tmp_path: Path):
    """The same for robot.launch.py."""
    return _describer(monkeypatch, tmp_path, ROBOT_LAUNCH_FILE)


def _nodes(actions):
    return [a for a in actions if type(a).__name__ == 'Node']


def _parse_ros_args(args: list[str]) -> tuple[str, dict[str, str]]:
    """(params file, {name: value text}) of ``fara run``'s ``--ros-args``."""
    params = {}
    for i, a in enumerate(args):
        if a == '-p':
            name, value = args[i + 1].split(':=', 1)
            params[name] = value
    return args[args.index('--params-file') + 1], params


def _as_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, list):  # YAML flow sequence, as rcl parses -p name:=[a, b]
        return '[' + ', '.join(_as_text(v) for v in value) + ']'
    return repr(value) if isinstance(value, float) else str(value)


def test_launch_declares_the_arguments_of_fara_run(launch) -> None:
    declared, _, _ = launch()
    assert declared == {'controller': 'proposed', 'mode': 'lockstep', 'duration': '30.0',
                        'bag': '', 'composed': 'false', 'namespace': '', 'params_file': '',
                        'use_sim_time': ''}


@pytest.mark.parametrize('mode', ['lockstep', 'realtime'])
def test_launch_starts_the_nodes_of_fara_run_with_its_parameters(launch, tmp_path: Path,
                                                                 mode: str) -> None:
    bag = tmp_path / 'runs' / 'smc'
    _, actions, config = launch(controller='smc', mode=mode, duration='12.5', bag=str(bag))
    nodes = _nodes(actions)
    # the suite's nodes in the registry's order, then the supervisor
    assert [n.kwargs['executable'] for n in nodes] == [
        *(i.executable for i in NODES), RUN_WATCH_NODE]
    req = RunRequest('smc', mode, 12.5, bag, config_dir=config)
    for info, node in zip(NODES, nodes):
        assert node.kwargs['package'] == info.package
        assert node.kwargs['name'] == info.node_name
        params_file, overrides = node.kwargs['parameters']
        assert params_file == str(config / info.config_file)
        assert overrides == run_parameters(req, info.stem)
        # fara run --processes hands the same file and values to the same executable
        run_file, run_values = _parse_ros_args(node_arguments(req, info.stem))
        assert run_file == params_file
        assert run_values == {k: _as_text(v) for k, v in overrides.items()}
    plant = dict(nodes[[i.stem for i in NODES].index('plant')].kwargs['parameters'][1])
    # observer, controller, recorder and the gate, which the plant waits for by name (step 0,
    # or in realtime its loop), and the run's controller node, whose commands it follows
    gate = {'min_subscribers': 4, 'gate_node': GATE_NODE, 'command_sources': ['fara_controller']}
    assert gate_readers(req)[-1] == GATE_NODE
    if mode == 'lockstep':
        assert plant == {'mode': 'lockstep', 'stop_after_s': 12.5, **gate}
    else:
        assert plant == {'mode': 'realtime', **gate}
    assert nodes[-1].kwargs['arguments'] == ['--mode', mode, '--duration', '12.5']


def test_composed_launch_runs_observer_and_controller_as_fara_control(launch,
                                                                    tmp_path: Path) -> None:
    bag = tmp_path / 'runs' / 'smc'
    _, actions, config = launch(controller='smc', bag=str(bag), composed='true')
    nodes = _nodes(actions)
    assert [n.kwargs['executable'] for n in nodes] == [
        'fara_control', *(i.executable for i in NODES if i.stem in ('recorder', 'plant')),
        RUN_WATCH_NODE]
    args = nodes[0].kwargs['arguments']
    assert nodes[0].kwargs['package'] == 'fara_controller'
    # both nodes' parameter files (each names its node) and the run's values of both
    files = [args[i + 1] for i, a in enumerate(args) if a == '--params-file']
    assert files == [str(config / 'observer.yaml'), str(config / 'controller.yaml')]
    req = RunRequest('smc', 'lockstep', 30.0, bag, config_dir=config)
    _, values = _parse_ros_args(args)
    expected = {**run_parameters(req, 'observer'), **run_parameters(req, 'controller')}
    assert values == {k: _as_text(v) for k, v in expected.items()}
    assert values['controller'] == 'smc' and values['use_sim_time'] == 'true'


def test_the_launch_ends_by_itself_when_the_watch_or_any_node_exits(launch, tmp_path) -> None:
    _, actions, _ = launch(bag=str(tmp_path / 'b'))
    handlers = [a.args[0] for a in actions if type(a).__name__ == 'RegisterEventHandler']
    targets = [h.kwargs['target_action'] for h in handlers]
    assert targets == _nodes(actions)  # every process, the watch included
    for h in handlers:
        assert type(h).__name__ == 'OnProcessExit'
        (shutdown,) = h.kwargs['on_exit']
        assert type(shutdown).__name__ == 'Shutdown'


def test_without_a_bag_there_is_no_recorder_and_one_subscriber_fewer(launch) -> None:
    _, actions, _ = launch(bag='')
    nodes = _nodes(actions)
    assert 'fara_recorder' not in [n.kwargs['executable'] for n in nodes]
    plant = next(n for n in nodes if n.kwargs['executable'] == 'fara_plant')
    assert plant.kwargs['parameters'][1]['min_subscribers'] == 3  # no recorder
    assert nodes[-1].kwargs['arguments'][-1] == '--no-recorder'


@pytest.mark.parametrize('arguments, message', [
    ({'mode': 'fast'}, 'mode must be lockstep or realtime'),
    ({'duration': '1e9'}, 'duration must lie in'),
    ({'duration': '0.0001'}, 'at least one control step'),
])
def test_the_launch_refuses_what_fara_run_refuses(launch, arguments, message) -> None:
    with pytest.raises(RunError, match=message):
        launch(**arguments)


@pytest.mark.ros
@pytest.mark.slow
def test_what_the_launch_starts_runs_ends_and_stops_like_fara_run(tmp_path: Path) -> None:
    """The processes the description starts (the four nodes with the run's parameters, and
    fara_run_watch), without launch: the watch opens the gate and exits 0 at the duration;
    then every node gets SIGINT at once, as launch's Shutdown sends it. The bag holds states
    0..N and the offline trajectory."""
    import os
    import signal
    import subprocess

    from test_run import check_bag_matches_offline

    from fara_bringup.bringup.processes import start_node_process
    from fara_bringup.domains import lease_domain

    bag = tmp_path / 'bag'
    with lease_domain() as lease:
        req = RunRequest('proposed', 'lockstep', 0.5, bag, domain_id=lease.domain_id)
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id))
        procs = [start_node_process(req, info.stem, env) for info in NODES]
        try:
            watch = subprocess.run(
                [sys.executable, '-m', 'fara_bringup.nodes.run_watch', '--mode', 'lockstep',
                 '--duration', '0.5', '--ros-args', '-p', 'use_sim_time:=false'],
                env=env, capture_output=True, text=True, timeout=300)
            assert watch.returncode == 0, watch.stderr
            assert 'run done: 0.500 s' in watch.stderr
            for p in procs:
                p.send_signal(signal.SIGINT)
            assert [p.wait(timeout=60) for p in procs] == [0] * len(procs)
        finally:
            for p in procs:
                if p.poll() is None:
                    p.kill()
                    p.wait()
    check_bag_matches_offline(bag, 'proposed', 0.5)


def test_a_recorder_logging_on_the_node_clock_gets_clock_with_every_state(tmp_path: Path) -> None:
    """log_time: clock stamps each message with the recorder's node clock, which moves only
    with /clock: the lockstep plant then sends it with every state (clock_period_s = dt_s),
    unless the run overrides clock_period_s itself; with the default log time it is left at
    the plant's parameter file's."""
    bag = tmp_path / 'b'
    clock = {'recorder': {'log_time': 'clock'}}
    req = RunRequest('smc', 'lockstep', 1.0, bag, overrides=clock)
    assert run_parameters(req, 'plant')['clock_period_s'] == control_period_s(req) == 0.001
    assert run_parameters(req, 'recorder')['use_sim_time'] is True
    assert 'clock_period_s' not in run_parameters(RunRequest('smc', 'lockstep', 1.0, bag),
                                                  'plant')
    assert 'clock_period_s' not in run_parameters(
        RunRequest('smc', 'realtime', 1.0, bag, overrides=clock), 'plant')
    mine = RunRequest('smc', 'lockstep', 1.0, bag,
                      overrides={**clock, 'plant': {'clock_period_s': '0.005'}})
    _, values = _parse_ros_args(node_arguments(mine, 'plant'))
    assert values['clock_period_s'] == '0.005'


USER_PARAMS = '/**:\n  ros__parameters:\n    torque_limits_nm: [100.0, 100.0, 50.0]\n'


def test_namespace_params_file_and_use_sim_time(launch, tmp_path: Path) -> None:
    """Every node and the watch in the namespace; the user's file after each node's own and
    before the run's values; use_sim_time on the observer and controller; the recorder, whose
    topics are absolute, remapped to the namespaced ones (the globals stay)."""
    mine = tmp_path / 'my_arm.yaml'
    mine.write_text(USER_PARAMS)
    bag = tmp_path / 'bag'
    _, actions, config = launch(bag=str(bag), namespace='arm', params_file=str(mine),
                                use_sim_time='false')
    nodes = _nodes(actions)
    assert [n.kwargs['namespace'] for n in nodes] == ['/arm'] * (len(NODES) + 1)
    req = RunRequest('proposed', 'lockstep', 30.0, bag, config_dir=config)
    for info, node in zip(NODES, nodes):
        own, user, values = node.kwargs['parameters']
        assert (own, user) == (str(config / info.config_file), str(mine))
        expected = run_parameters(req, info.stem)
        if info.stem in ('observer', 'controller'):
            expected['use_sim_time'] = False  # as given (the run's is true in lockstep)
        assert values == expected
    recorder = next(n for n in nodes if n.kwargs['executable'] == 'fara_recorder')
    assert dict(recorder.kwargs['remappings']) == {
        '/joint_states': '/arm/joint_states',
        '/effort_controller/commands': '/arm/effort_controller/commands',
        '/disturbance_estimate': '/arm/disturbance_estimate',
        '/disturbance_truth': '/arm/disturbance_truth', '/reference': '/arm/reference',
        '/robot_description': '/arm/robot_description'}  # not /diagnostics, /clock
    _, plain, _ = launch(bag=str(bag))
    assert all('namespace' not in n.kwargs and len(n.kwargs.get('parameters', [1, 2])) == 2
               for n in _nodes(plain))


def test_a_composed_launch_takes_the_params_file_and_use_sim_time(launch, tmp_path) -> None:
    mine = tmp_path / 'my_arm.yaml'
    mine.write_text(USER_PARAMS)
    _, actions, config = launch(composed='true', params_file=str(mine), use_sim_time='true',
                                namespace='/arm/left')
    composed = _nodes(actions)[0]
    args = composed.kwargs['arguments']
    files = [args[i + 1] for i, a in enumerate(args) if a == '--params-file']
    assert files == [str(config / 'observer.yaml'), str(config / 'controller.yaml'), str(mine)]
    assert _parse_ros_args(args)[1]['use_sim_time'] == 'true'
    assert composed.kwargs['namespace'] == '/arm/left'


@pytest.mark.parametrize('arguments, message', [
    ({'namespace': '1arm'}, 'namespace must be a ROS name'),
    ({'namespace': 'arm//x'}, 'namespace must be a ROS name'),
    ({'params_file': '/no/such/file.yaml'}, 'params_file /no/such/file.yaml: no such file'),
    ({'use_sim_time': 'maybe'}, 'use_sim_time must be true, false or empty'),
])
def test_the_launch_refuses_a_bad_argument_in_one_line(launch, robot_launch, arguments,
                                                       message) -> None:
    for describe in (launch, robot_launch):
        with pytest.raises(RunError, match=message):
            describe(**arguments)


def test_the_robot_launch_starts_the_observer_and_controller_only(robot_launch,
                                                                   tmp_path) -> None:
    declared, actions, config = robot_launch()
    assert declared == {'controller': 'proposed', 'composed': 'false', 'namespace': '',
                        'params_file': '', 'use_sim_time': 'false'}
    nodes = _nodes(actions)
    assert [(n.kwargs['package'], n.kwargs['executable'], n.kwargs['name']) for n in nodes] == [
        ('fara_observer', 'fara_observer', 'fara_observer'),
        ('fara_controller', 'fara_controller', 'fara_controller')]
    assert [n.kwargs['parameters'] for n in nodes] == [
        [str(config / 'observer.yaml'), {'use_sim_time': False}],
        [str(config / 'controller.yaml'), {'use_sim_time': False, 'controller': 'proposed'}]]
    handlers = [a.args[0] for a in actions if type(a).__name__ == 'RegisterEventHandler']
    assert [h.kwargs['target_action'] for h in handlers] == nodes  # an exit ends the launch
    mine = tmp_path / 'arm.yaml'
    mine.write_text(USER_PARAMS)
    _, actions, _ = robot_launch(controller='smc', namespace='arm', params_file=str(mine),
                                 use_sim_time='true')
    nodes = _nodes(actions)
    assert [n.kwargs['namespace'] for n in nodes] == ['/arm', '/arm']
    assert nodes[1].kwargs['parameters'] == [str(config / 'controller.yaml'), str(mine),
                                             {'use_sim_time': True, 'controller': 'smc'}]
    _, actions, _ = robot_launch(composed='true', controller='ctc')
    (composed,) = _nodes(actions)
    assert (composed.kwargs['package'], composed.kwargs['executable']) == (
        'fara_controller', 'fara_control')
    _, values = _parse_ros_args(composed.kwargs['arguments'])
    assert values == {'use_sim_time': 'false', 'controller': 'ctc'}
    with pytest.raises(RunError, match='controller must be one of'):
        robot_launch(controller='pid')


def _command(node: Any, tmp: Path) -> list[str]:
    """The command line launch_ros gives a Node action: the executable, its arguments, then
    ``--ros-args`` with its name, namespace, parameters (a dict written to a file, as
    launch_ros does) and remappings."""
    import yaml

    from fara_bringup.bringup.processes import executable

    kw = node.kwargs
    cmd = [str(executable(kw['package'], kw['executable'])), *kw.get('arguments', []),
           '--ros-args']
    if 'name' in kw:
        cmd += ['-r', f'__node:={kw["name"]}']
    if 'namespace' in kw:
        cmd += ['-r', f'__ns:={kw["namespace"]}']
    for i, p in enumerate(kw.get('parameters', [])):
        if isinstance(p, dict):
            path = tmp / f'{kw["executable"]}_{i}.yaml'
            path.write_text(yaml.safe_dump({'/**': {'ros__parameters': p}}))
            p = str(path)
        cmd += ['--params-file', p]
    for a, b in kw.get('remappings', []):
        cmd += ['-r', f'{a}:={b}']
    return cmd


@pytest.mark.ros
@pytest.mark.slow
def test_a_namespaced_launch_runs_ends_and_records_like_fara_run(launch, tmp_path) -> None:
    """The processes the description starts in namespace /arm, as launch_ros would start
    them: the watch finds every node by its name in /arm, opens the gate there, and exits 0
    at the duration; the recorder, remapped, records the run under the contract's names."""
    import os
    import signal
    import subprocess

    from test_run import check_bag_matches_offline

    from fara_bringup.domains import lease_domain

    bag = tmp_path / 'bag'
    _, actions, _ = launch(bag=str(bag), duration='0.5', namespace='arm')
    nodes = _nodes(actions)
    with lease_domain() as lease:
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id))
        procs = [subprocess.Popen(_command(n, tmp_path), env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True) for n in nodes[:-1]]
        try:
            watch = subprocess.run(_command(nodes[-1], tmp_path), env=env, capture_output=True,
                                   text=True, timeout=300)
            assert watch.returncode == 0, watch.stderr
            assert 'run done: 0.500 s' in watch.stderr, watch.stderr
            for p in procs:
                p.send_signal(signal.SIGINT)
            assert [p.wait(timeout=60) for p in procs] == [0] * len(procs)
        finally:
            for p in procs:
                if p.poll() is None:
                    p.kill()
                    p.wait()
    check_bag_matches_offline(bag, 'proposed', 0.5)
