"""Start the suite for one run: the four nodes in one process, or as four OS processes.

Both ways give every node its own parameter file and overrides on the command line, exactly
as ``ros2 run <pkg> <exe> --ros-args --params-file config/<node>.yaml -p name:=value`` would:

* in-process: ``Node(cli_args=...)`` for plant, observer, controller and recorder, all on one
  executor (rclpy's EventsExecutor, see :mod:`fara_common.ros.executor`) in one Context;
* ``processes``: the four executables as child processes (``lib/<pkg>/<exe>`` of a colcon
  install when the ament index knows the package, else the console scripts beside this
  Python), watched from a small monitor node; stopped with SIGINT, plant first, recorder last.

Lockstep: the plant publishes step 0 only once joint_states has ``min_subscribers = 4``
subscribers: observer, controller, recorder and a gate subscription of the bringup itself,
which it opens only after every topic the recorder records has a matched publisher (in one
process: the recorder's own subscriptions report it; as processes: the ROS graph does). The
plant stops at ``stop_after_s = duration``, so the bag holds steps 0..N exactly. Realtime: the
run lasts ``duration`` seconds of wall time.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from fara_bringup.config_files import config_dir as default_config_dir
from fara_common.errors import FaraError

NODES = (
    ('fara_bringup', 'fara_recorder', 'recorder'),
    ('fara_observer', 'fara_observer', 'observer'),
    ('fara_controller', 'fara_controller', 'controller'),
    ('fara_sim', 'fara_plant', 'plant'),
)
"""(package, executable = node name, config file stem), in start order; stopped in reverse
order except the recorder, which is stopped last."""

GATE_SUBSCRIBERS = 4
"""joint_states subscribers the lockstep plant waits for: observer, controller, recorder and
the bringup's gate."""

READY_TIMEOUT_S = 30.0
"""How long the nodes may take to find each other before the run is abandoned (wall s)."""

SPIN_BATCH = 32
"""Events handled between two progress checks of an in-process run."""

STALL_S = 20.0
"""Lockstep: give up if the simulated time does not advance for this long (wall s)."""


class RunError(FaraError):
    """The run could not be carried out (a node failed, the loop stalled)."""


@dataclass(frozen=True)
class RunRequest:
    """What to run."""

    controller: str
    mode: str
    duration_s: float
    bag: Path
    config_dir: Path | None = None
    overrides: dict[str, dict[str, str]] = field(default_factory=dict)
    """Extra ``-p name:=value`` per node stem ('plant', 'observer', 'controller', 'recorder')."""
    domain_id: int | None = None
    """ROS domain id; None: ``ROS_DOMAIN_ID`` of the environment (rclpy's default)."""


@dataclass
class RunOutcome:
    """What happened."""

    bag: Path
    sim_time_s: float
    wall_time_s: float
    recorded: dict[str, int]
    cpu_s: dict[str, float] = field(default_factory=dict)
    """CPU time (user + system, s) of each node process (``processes`` runs only)."""

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float('nan')


def node_arguments(req: RunRequest, stem: str) -> list[str]:
    """``--ros-args`` of one node for this run."""
    cfg = Path(req.config_dir) if req.config_dir is not None else default_config_dir()
    params: dict[str, str] = {}
    lockstep = req.mode == 'lockstep'
    if stem == 'plant':
        params['mode'] = req.mode
        if lockstep:
            params['stop_after_s'] = repr(float(req.duration_s))
            params['min_subscribers'] = str(GATE_SUBSCRIBERS)
    elif stem == 'recorder':
        # Its log time is the system clock at reception unless log_time = clock: only then
        # does it need the simulated clock (one /clock callback less per step otherwise).
        from fara_common.parameters import load_ros_params

        log_time = req.overrides.get('recorder', {}).get(
            'log_time', load_ros_params(cfg / 'recorder.yaml').get('log_time'))
        clock = log_time == 'clock'
        params['use_sim_time'] = 'true' if lockstep and clock else 'false'
    else:
        params['use_sim_time'] = 'true' if lockstep else 'false'
    if stem == 'controller':
        params['controller'] = req.controller
    if stem == 'recorder':
        params['bag_path'] = str(req.bag)
    params.update(req.overrides.get(stem, {}))
    args = ['--ros-args', '--params-file', str(cfg / f'{stem}.yaml')]
    for name, value in params.items():
        args += ['-p', f'{name}:={value}']
    return args


def check_request(req: RunRequest) -> None:
    """Refuse a run that cannot start, before any node does."""
    if req.mode not in ('lockstep', 'realtime'):
        raise RunError(f'mode must be lockstep or realtime, got {req.mode!r}')
    if not req.duration_s > 0:
        raise RunError(f'duration must be > 0 s, got {req.duration_s}')
    if req.bag.exists():
        raise RunError(f'bag directory {req.bag} already exists; choose a new one')
    try:
        req.bag.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunError(f'cannot create the parent of {req.bag}: {exc}') from exc


def run_in_process(req: RunRequest, progress: Callable[[float], None] | None = None) -> RunOutcome:
    """All four nodes on one executor in this process."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from fara_bringup.nodes.recorder_node import RecorderNode
    from fara_common.errors import DomainError
    from fara_common.ros.executor import freeze_heap, make_executor
    from fara_controller.nodes.controller_node import ControllerNode
    from fara_observer.nodes.observer_node import ObserverNode
    from fara_sim.nodes.plant_node import PlantNode

    check_request(req)
    classes = {'plant': PlantNode, 'observer': ObserverNode, 'controller': ControllerNode,
               'recorder': RecorderNode}
    context = Context()
    rclpy.init(context=context, args=[], domain_id=req.domain_id)
    executor = make_executor(context)
    nodes: list = []
    recorder = plant = None
    start = time.monotonic()
    sim_s = 0.0
    try:
        for _, _, stem in NODES:
            try:
                node = classes[stem](context=context, cli_args=node_arguments(req, stem))
            except DomainError as exc:
                raise RunError(f'{stem}: invalid parameters: {exc}') from exc
            nodes.append(node)
            executor.add_node(node)
        recorder, plant = nodes[0], nodes[-1]
        freeze_heap()
        expected = set(published_topics(req, recorder.matched_publishers()))
        _wait(executor, lambda: not unmatched(nodes, expected),
              lambda: 'no matched publisher for ' + ', '.join(unmatched(nodes, expected)))
        gate = Node('fara_run_gate', context=context)
        gate.create_subscription(JointState, 'joint_states', lambda _msg: None, 1)
        nodes.insert(0, gate)
        executor.add_node(gate)
        start = time.monotonic()
        last_ns, last_change, last_report = -1, start, 0.0
        stop_ns = round(req.duration_s * 1e9)
        while context.ok():
            # spin_once returns after each event, so the checks below run once per batch of
            # SPIN_BATCH events (a lockstep step is ~14). (With rclpy 7.1.6 a wall timer +
            # spin_until_future_complete on the EventsExecutor stalled.)
            for _ in range(SPIN_BATCH):
                executor.spin_once(timeout_sec=0.01)
            now = time.monotonic()
            if req.mode == 'lockstep':
                ns = plant.core.plant.time_ns
                sim_s = ns / 1e9
                if ns != last_ns:
                    if last_ns <= 0 < ns:
                        start = now  # discovery is not part of the run: time from step 1 on
                    last_ns, last_change = ns, now
                elif now - last_change > STALL_S:
                    raise RunError(f'lockstep run stalled at t = {sim_s:.3f} s: no command for '
                                   f'{STALL_S:g} s')
                done = ns >= stop_ns
            else:
                sim_s = now - start
                done = sim_s >= req.duration_s
            if progress is not None and (done or now - last_report >= 0.1):
                last_report = now
                progress(min(sim_s, req.duration_s))
            if done:
                break
        wall = time.monotonic() - start
        if req.mode == 'lockstep':  # realtime: the plant keeps publishing; nothing to wait for
            _drain(executor, recorder)
    finally:
        closing_error = None
        if recorder is not None:
            try:
                recorder.close()
            except DomainError as exc:
                closing_error = exc
        for node in reversed(nodes):
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)
        if closing_error is not None:
            raise RunError(str(closing_error))
    return RunOutcome(req.bag, sim_s, wall, recorder.received_counts())


def unmatched(nodes: Iterable, topics: set[str]) -> list[str]:
    """``node: topic`` for every subscription of ``nodes`` to one of ``topics`` that has not
    yet matched every publisher of that topic among ``nodes``."""
    from collections import Counter

    publishers = Counter(p.topic_name for n in nodes for p in n.publishers)
    return [f'{n.get_name()}: {s.topic_name}' for n in nodes for s in n.subscriptions
            if s.topic_name in topics and s.get_publisher_count() < publishers[s.topic_name]]


def _wait(executor, ready: Callable[[], bool], why: Callable[[], str],
          timeout_s: float = READY_TIMEOUT_S) -> None:
    """Spin until ``ready()``; RunError with ``why()`` after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while not ready():
        if time.monotonic() > end:
            raise RunError(f'the nodes did not connect within {timeout_s:g} s: {why()}')
        executor.spin_once(timeout_sec=0.02)


def _drain(executor, recorder, quiet_s: float = 0.3, limit_s: float = 5.0) -> None:
    """Spin until the recorder has received nothing new for ``quiet_s`` (messages in flight
    at the end of the run reach the bag), at most ``limit_s``. /diagnostics, which keeps
    coming at 10 Hz, does not count."""
    end = time.monotonic() + limit_s
    count, since = -1, time.monotonic()
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
        counts = recorder.received_counts()
        now, total = time.monotonic(), sum(counts.values()) - counts.get('/diagnostics', 0)
        if total != count:
            count, since = total, now
        elif now - since >= quiet_s:
            return


def executable(package: str, name: str) -> Path:
    """Where ``ros2 run package name`` finds the executable: ``<prefix>/lib/<package>/<name>``
    through the ament index, else the console script of this environment."""
    try:
        from ament_index_python.packages import get_package_prefix

        path = Path(get_package_prefix(package)) / 'lib' / package / name
        if path.is_file():
            return path
    except Exception:  # noqa: BLE001 - not in an ament index: use this environment's script
        pass
    path = Path(sys.executable).with_name(name)
    if not path.is_file():
        raise RunError(f'cannot find the executable {name} of {package}')
    return path


def run_processes(req: RunRequest, progress: Callable[[float], None] | None = None) -> RunOutcome:
    """The four executables as separate processes, watched by a monitor node here."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    check_request(req)
    procs: dict[str, subprocess.Popen] = {}
    context = Context()
    rclpy.init(context=context, args=[], domain_id=req.domain_id)
    env = dict(os.environ)
    if req.domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(req.domain_id)
    monitor = Node('fara_run_monitor', context=context)
    seen: dict = {'first_ns': None, 'first_wall': None, 'last_ns': None, 'count': 0}

    def on_state(msg: JointState) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if seen['first_ns'] is None:
            seen['first_ns'], seen['first_wall'] = ns, time.monotonic()
        seen['last_ns'] = ns
        seen['count'] += 1

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(monitor)
    try:
        for package, name, stem in NODES:
            cmd = [str(executable(package, name)), *node_arguments(req, stem)]
            procs[stem] = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env)
        topics = published_topics(req, recorded_topics(req))

        # The graph, not the matching, is visible from here: every recorded topic needs its
        # publisher and the recorder, and the loop's own links their subscribers too.
        loop_subscribers = {'/joint_states': 3, '/disturbance_estimate': 2,
                            '/effort_controller/commands': 2}

        def missing() -> list[str]:
            return [t for t in topics
                    if not monitor.count_publishers(t)
                    or monitor.count_subscribers(t) < loop_subscribers.get(t, 1)]

        def alive() -> bool:
            for stem, proc in procs.items():
                if proc.poll() is not None:
                    raise RunError(f'{stem} exited early with status {proc.returncode}')
            return not missing()

        _wait(executor, alive, lambda: 'no publisher or no recorder on ' + ', '.join(missing()))
        monitor.create_subscription(JointState, 'joint_states', on_state, qos_profile_sensor_data)
        start = time.monotonic()
        last_ns, last_change = None, start
        sim_s = 0.0
        while True:
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            for stem, proc in procs.items():
                if proc.poll() is not None:
                    raise RunError(f'{stem} exited early with status {proc.returncode}')
            if req.mode == 'lockstep':
                if seen['last_ns'] is not None:
                    sim_s = seen['last_ns'] / 1e9
                if seen['last_ns'] != last_ns:
                    last_ns, last_change = seen['last_ns'], now
                elif now - last_change > STALL_S:
                    raise RunError(f'lockstep run stalled at t = {sim_s:.3f} s')
                done = sim_s >= req.duration_s - 1e-9
            else:
                sim_s = now - start
                done = sim_s >= req.duration_s
            if progress is not None:
                progress(min(sim_s, req.duration_s))
            if done:
                break
        # Wall time from the first state on (process start-up is not part of the run).
        wall = time.monotonic() - (seen['first_wall'] or start)
        time.sleep(0.5)  # let the recorder take what is in flight
        cpu = {stem: _cpu_seconds(proc.pid) for stem, proc in procs.items()}
    finally:
        failures = _stop(procs)
        executor.remove_node(monitor)
        executor.shutdown()
        monitor.destroy_node()
        rclpy.try_shutdown(context=context)
    if failures:
        raise RunError('; '.join(failures))
    return RunOutcome(req.bag, sim_s, wall, {'/joint_states (seen by the monitor)': seen['count']},
                      cpu)


def published_topics(req: RunRequest, recorded: Iterable[str]) -> list[str]:
    """The recorded topics that this run publishes (no /clock in realtime)."""
    return [t for t in recorded if not (t == '/clock' and req.mode != 'lockstep')]


def recorded_topics(req: RunRequest) -> list[str]:
    """Topics the recorder of this run records (its parameter file and overrides)."""
    from fara_bringup.nodes.recorder_node import topic_type
    from fara_common.parameters import load_ros_params

    cfg = Path(req.config_dir) if req.config_dir is not None else default_config_dir()
    values = load_ros_params(cfg / 'recorder.yaml')
    return [topic_type(e)[0] for e in values.get('topics', [])]


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a live process (s), from /proc (Linux); NaN elsewhere."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return float('nan')


def _stop(procs: dict[str, subprocess.Popen], timeout_s: float = 10.0) -> list[str]:
    """SIGINT every process (plant first, recorder last), wait, kill what hangs; returns the
    failures."""
    failures = []
    order = [s for s in ('plant', 'controller', 'observer') if s in procs]
    order += [s for s in ('recorder',) if s in procs]
    for stem in order:
        proc = procs[stem]
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            failures.append(f'{stem} did not stop on SIGINT within {timeout_s:g} s (killed)')
            continue
        if proc.returncode not in (0, -signal.SIGINT):
            failures.append(f'{stem} exited with status {proc.returncode}')
    return failures


def run(req: RunRequest, processes: bool = False,
        progress: Callable[[float], None] | None = None) -> RunOutcome:
    """Carry out one run (see module docstring)."""
    os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    out = (run_processes if processes else run_in_process)(req, progress)
    from fara_bringup.analysis.integrity import bag_problems

    found = bag_problems(req.bag)  # a bag mixing systems is no success (issue 8)
    if found:
        raise RunError(f'the bag {req.bag} is not one run of one system: {"; ".join(found)} '
                       '(another fara run on this ROS domain? use another ROS_DOMAIN_ID)')
    return out
