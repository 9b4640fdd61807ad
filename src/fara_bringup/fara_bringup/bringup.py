"""Start the suite for one run: the four nodes in one process, or as four OS processes.

Both ways give every node its own parameter file and overrides on the command line, exactly
as ``ros2 run <pkg> <exe> --ros-args --params-file config/<node>.yaml -p name:=value`` would:

* in-process: ``Node(cli_args=...)`` for plant, observer, controller and recorder on one
  executor (rclpy's EventsExecutor, see :mod:`fara_common.ros.executor`) in one Context, or
  with ``RunRequest.recorder_process`` the recorder as a process of its own (not sharing the
  loop's interpreter and GIL; slower here, see there);
* ``processes``: the four executables as child processes (``lib/<pkg>/<exe>`` of a colcon
  install when the ament index knows the package, else the console scripts beside this
  Python), each in a process group of its own and told to die with this process
  (``PR_SET_PDEATHSIG``, :func:`fara_common.ros.signals.die_with_parent`), watched from a small
  monitor node; stopped with SIGINT, plant first, recorder last.

The node list is :data:`fara_bringup.registry.NODES`; one supervision loop (:func:`_supervise`)
watches both kinds of run: progress, a stalled lockstep loop, a node process that died, and
SIGINT/SIGTERM, which only record a stop request (:class:`fara_common.ros.signals.StopRequest`)
that the loop turns into :class:`~fara_common.ros.signals.Interrupted` between two spins; the
nodes are then stopped in order and the bag closed with its ``metadata.yaml``.

Before any node starts, the run's domain is probed for a second system
(:class:`ForeignWatch`, for :data:`PROBE_S`, then on while the nodes connect and once a second
during the run): a plant, observer or controller that already publishes on the loop's topics
would mix its messages into this run, so the run is refused.

Lockstep: the plant publishes step 0 only once joint_states has ``min_subscribers = 4``
subscribers: observer, controller, recorder and a gate subscription of the bringup itself,
which it opens only after every topic the recorder records is connected (an in-process
recorder: its subscriptions have matched every publisher; a recorder process: this run's
publishers have matched its subscriptions; as processes: the ROS graph shows them). The
plant stops at ``stop_after_s = duration``, so the bag holds steps 0..N exactly. Realtime: the
run lasts ``duration`` seconds of wall time.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any

from fara_bringup.config_files import config_dir as default_config_dir
from fara_bringup.registry import BY_STEM, NODES, STOP_ORDER
from fara_common.errors import FaraError
from fara_common.ros.signals import PARENT_PID_ENV, StopRequest, blocked_signals

GATE_SUBSCRIBERS = 4
"""joint_states subscribers the lockstep plant waits for: observer, controller, recorder and
the bringup's gate (one fewer without a recorder)."""

READY_TIMEOUT_S = 60.0
"""How long the nodes may take to find each other before the run is abandoned (wall s)."""

SPIN_BATCH = 32
"""Events handled between two progress checks of an in-process run."""

STALL_S = 20.0
"""Lockstep: give up if the simulated time does not advance for this long (wall s)."""

MAX_DURATION_S = 600.0
"""Longest run accepted (simulated s in lockstep, wall s in realtime): 20 times the paper's
30 s. The bag grows by ~1 MB per simulated second, the offline loop keeps every step."""

PROBE_S = 1.5
"""How long the domain is watched for a second system before the nodes start (wall s).
Discovery of a participant in another process took 0-0.6 s here; the run goes on checking
while its nodes connect and once a second while it runs."""
SETTLE_WATCH_S = 4.0
"""A run reports success only after the graph was watched this long in all (s, from the
probe on): discovery of another system can take longer than a short lockstep run."""
SETTLE_TIMEOUT_S = 5.0
"""At most this long (s) waiting at the end for publishers' node names to be discovered."""

LOOP_TOPICS = ('/joint_states', '/effort_controller/commands', '/disturbance_estimate',
               '/clock')
"""Topics a second plant, controller or observer would publish into this run."""


class RunError(FaraError):
    """The run could not be carried out (a node failed, the loop stalled)."""


@dataclass(frozen=True)
class RunRequest:
    """What to run."""

    controller: str
    mode: str
    duration_s: float
    bag: Path | None
    """Bag directory to create; None only for a run without recorder (the launch file's
    ``bag:=''``)."""
    config_dir: Path | None = None
    overrides: dict[str, dict[str, str]] = field(default_factory=dict)
    """Extra ``-p name:=value`` per node stem ('plant', 'observer', 'controller', 'recorder')."""
    domain_id: int | None = None
    """ROS domain id; None: ``ROS_DOMAIN_ID`` of the environment (rclpy's default)."""
    standby: tuple[str, ...] = ()
    """Laws whose per-law controller nodes (``fara_<law>``, ``ros2 run fara_controller <law>``)
    run beside the active controller in standby (``active: false``): they step on every state,
    publish nothing, and can be switched to (``ros2 param set /fara_smc active true``)."""
    recorder_process: bool = False
    """In-process runs: the recorder in a process of its own (its own interpreter and GIL,
    beside the control loop on the other core; ``fara run --recorder-process``). Not the
    default: measured on this 2-core machine it made the loop slower (lockstep real-time factor
    3.06 against 3.17 in one run of bench/ros_bench.py, 2.46 against 2.85 in an earlier one:
    each message to another process costs the loop's thread more than the in-process
    recorder's raw take; realtime, measured earlier: 18 % of the states commanded against
    84-97 %)."""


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


def run_parameters(req: RunRequest, stem: str) -> dict[str, bool | int | float | str]:
    """The parameters a run sets on node ``stem`` on top of its parameter file (typed values;
    the launch file passes the same dict). Overrides of ``req`` are not included."""
    lockstep = req.mode == 'lockstep'
    params: dict[str, bool | int | float | str] = {}
    if stem == 'plant':
        params['mode'] = req.mode
        if lockstep:
            params['stop_after_s'] = float(req.duration_s)
            params['min_subscribers'] = (GATE_SUBSCRIBERS - int(req.bag is None)
                                         + len(req.standby))
            if req.bag is not None and _recorder_log_time(req) == 'clock':
                # the recorder's log times are its node clock: /clock with every state, or
                # up to clock_period_s / dt_s states would share one (an override still wins)
                params['clock_period_s'] = control_period_s(req)
    elif stem == 'recorder':
        # Its log time is the system clock at reception unless log_time = clock: only then
        # does it need the simulated clock (no /clock callback otherwise).
        params['use_sim_time'] = lockstep and _recorder_log_time(req) == 'clock'
        params['bag_path'] = str(req.bag)
        if lockstep:  # the plant's gate waits for /joint_states: the recorder's last one
            params['joint_states_last'] = True
    else:
        params['use_sim_time'] = lockstep and BY_STEM[stem].sim_time
    if stem == 'controller':
        params['controller'] = req.controller
    return params


def _recorder_log_time(req: RunRequest) -> object:
    """The recorder's ``log_time`` in this run (its parameter file and overrides)."""
    from fara_common.parameters import load_ros_params

    return req.overrides.get('recorder', {}).get(
        'log_time', load_ros_params(_config_dir(req) / 'recorder.yaml').get('log_time'))


def _ros_value(value: bool | int | float | str) -> str:
    """A parameter value as ``-p name:=VALUE`` text (YAML, as rcl parses it)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _config_dir(req: RunRequest) -> Path:
    return Path(req.config_dir) if req.config_dir is not None else default_config_dir()


def standby_arguments(req: RunRequest, law: str) -> list[str]:
    """``--ros-args`` of the standby controller node of ``law`` (the controller's parameter
    file; its law is fixed by the node itself)."""
    params = {'use_sim_time': _ros_value(req.mode == 'lockstep'), 'active': 'false'}
    args = ['--ros-args', '--params-file',
            str(_config_dir(req) / BY_STEM['controller'].config_file)]
    for name, value in params.items():
        args += ['-p', f'{name}:={value}']
    return args


def node_arguments(req: RunRequest, stem: str) -> list[str]:
    """``--ros-args`` of one node for this run."""
    params = {k: _ros_value(v) for k, v in run_parameters(req, stem).items()}
    params.update(req.overrides.get(stem, {}))
    args = ['--ros-args', '--params-file', str(_config_dir(req) / BY_STEM[stem].config_file)]
    for name, value in params.items():
        args += ['-p', f'{name}:={value}']
    return args


def check_request(req: RunRequest) -> None:
    """Refuse a run that cannot start, before any node does."""
    check_settings(req)
    _check_bag(req)


def check_launch_request(req: RunRequest) -> None:
    """What the launch file checks: the settings, and the bag if one is recorded."""
    check_settings(req)
    if req.bag is not None:
        _check_bag(req)


def check_settings(req: RunRequest) -> None:
    """Mode, duration (one control step to :data:`MAX_DURATION_S`), standby laws."""
    if req.mode not in ('lockstep', 'realtime'):
        raise RunError(f'mode must be lockstep or realtime, got {req.mode!r}')
    if req.standby:
        from fara_controller.laws import LAWS

        bad = [law for law in req.standby if law not in LAWS]
        if bad or req.controller in req.standby or len(set(req.standby)) < len(req.standby):
            raise RunError(f'standby laws must be distinct laws of {", ".join(sorted(LAWS))} '
                           f'other than the active {req.controller}, got '
                           f'{",".join(req.standby)}')
    if not 0 < req.duration_s <= MAX_DURATION_S:  # also refuses NaN
        raise RunError(f'duration must lie in (0, {MAX_DURATION_S:g}] s, got {req.duration_s}')
    dt_s = control_period_s(req)
    if req.duration_s < dt_s:
        raise RunError(f'duration must be at least one control step (dt_s = {dt_s:g} s), got '
                       f'{req.duration_s:g} s')


def _check_bag(req: RunRequest) -> None:
    if req.bag is None:
        raise RunError('a run of fara run records a bag: give its directory')
    if req.bag.exists():
        raise RunError(f'bag directory {req.bag} already exists; choose a new one')
    for parent in req.bag.parents:
        if parent.exists():
            if not parent.is_dir():
                raise RunError(f'cannot create {req.bag}: {parent} is not a directory')
            if not os.access(parent, os.W_OK | os.X_OK):
                raise RunError(f'cannot create {req.bag}: {parent} is not writable')
            break


def _make_parents(bag: Path) -> Path | None:
    """Create the missing parents of ``bag``; returns the topmost one created (or None)."""
    missing = [p for p in bag.parents if not p.exists()]
    try:
        bag.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunError(f'cannot create the parent of {bag}: {exc.strerror}') from None
    return missing[-1] if missing else None


class _Spinner:
    """What the supervision loop needs from a kind of run."""

    def spin(self) -> None:
        """Handle pending events (returns within ~0.05 s)."""
        raise NotImplementedError

    def sim_ns(self) -> int | None:
        """Lockstep: simulated time of the latest state (ns), None before the first."""
        raise NotImplementedError

    def check(self) -> None:
        """Raise RunError if a node failed."""


@dataclass
class _Started:
    """Set once the loop has made its first step (before that, a failed run leaves nothing)."""

    value: bool = False


def _supervise(req: RunRequest, loop: _Spinner, stop: StopRequest,
               progress: Callable[[float], None] | None,
               started_flag: _Started, foreign: ForeignWatch) -> tuple[float, float]:
    """Spin until the run is done; returns (simulated s, wall s from the first step on).

    The one supervision loop of both kinds of run: a stop request (SIGINT/SIGTERM) raises
    :class:`Interrupted`, a lockstep loop that does not advance for :data:`STALL_S` raises
    RunError, and so does a failed node (``loop.check``) and a second system publishing on
    the loop's topics (``foreign``, checked once a second).
    """
    lockstep = req.mode == 'lockstep'
    stop_ns = round(req.duration_s * 1e9)
    start = time.monotonic()
    started = not lockstep  # lockstep: discovery is not part of the run, time from step 1 on
    started_flag.value = started
    last_ns: int | None = None
    last_change, last_report, sim_s = start, 0.0, 0.0
    while True:
        loop.spin()
        stop.check()
        loop.check()
        foreign.check(every_s=1.0)
        now = time.monotonic()
        if lockstep:
            ns = loop.sim_ns()
            if ns is not None and ns != last_ns:
                if not started and ns > 0:
                    start, started = now, True
                    started_flag.value = True
                last_ns, last_change = ns, now
            elif now - last_change > STALL_S:
                raise RunError(f'lockstep run stalled at t = {sim_s:.3f} s: no new state for '
                               f'{STALL_S:g} s')
            sim_s = (last_ns or 0) / 1e9
            done = last_ns is not None and last_ns >= stop_ns
        else:
            sim_s = now - start
            done = sim_s >= req.duration_s
        if progress is not None and (done or now - last_report >= 0.1):
            last_report = now
            progress(min(sim_s, req.duration_s))
        if done:
            wall = time.monotonic() - start
            foreign.settle(loop.spin, stop)  # a second system discovered late still fails
            return sim_s, wall


def _wait(spin: Callable[[], None], ready: Callable[[], bool], why: Callable[[], str],
          stop: StopRequest, foreign: ForeignWatch,
          timeout_s: float = READY_TIMEOUT_S) -> None:
    """Spin until ``ready()``; RunError with ``why()`` after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while not ready():
        stop.check()
        foreign.check()
        if time.monotonic() > end:
            raise RunError(f'the nodes did not connect within {timeout_s:g} s: {why()}')
        spin()


class ForeignWatch:
    """Publishers on the loop's topics that are not this run's (another plant, observer or
    controller on the same domain): ``own()`` gives, per topic, the names of this run's nodes
    that may publish there (each once; a name twice: two of that node), the graph of ``node``
    the publishers by node name. An endpoint whose node the graph has not discovered yet
    (``_NODE_NAME_UNKNOWN_``) is left for the next check. :meth:`check` raises RunError naming
    them."""

    def __init__(self, node, own: Callable[[], Mapping[str, Iterable[str]]],
                 topics: Iterable[str] = LOOP_TOPICS) -> None:
        self.node, self.own, self.topics = node, own, list(topics)
        self._next = 0.0
        self._since = time.monotonic()

    def found(self) -> dict[str, int]:
        from collections import Counter

        own = self.own()
        out = {}
        for t in self.topics:
            names = Counter(i.node_name for i in self.node.get_publishers_info_by_topic(t)
                            if '_NODE_NAME_UNKNOWN_' not in i.node_name)
            names.subtract(Counter(own.get(t, ())))
            if (n := sum(c for c in names.values() if c > 0)) > 0:
                out[t] = n
        return out

    def check(self, every_s: float = 0.0) -> None:
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + every_s
        found = self.found()
        if found:
            domain = self.node.context.get_domain_id()
            listing = ', '.join(f'{t} ({n} publisher{"s" if n > 1 else ""})'
                                for t, n in found.items())
            raise RunError(f'another ROS system already publishes in ROS domain {domain}: '
                           f'{listing}; stop it, or run with --isolated (a domain of its own) '
                           f'or another ROS_DOMAIN_ID')

    def unnamed(self) -> bool:
        """True while a publisher on the loop's topics has no discovered node name yet."""
        return any('_NODE_NAME_UNKNOWN_' in i.node_name for t in self.topics
                   for i in self.node.get_publishers_info_by_topic(t))

    def settle(self, spin: Callable[[], None], stop: StopRequest,
               watch_s: float = SETTLE_WATCH_S, timeout_s: float = SETTLE_TIMEOUT_S) -> None:
        """At the end of a run, before it reports success: watch until the graph has been
        watched for ``watch_s`` in all (a short lockstep run can end before discovery of
        another system completes) and every publisher on the loop's topics has a node name
        (up to ``timeout_s``), then :meth:`check` once more."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and (
                time.monotonic() - self._since < watch_s or self.unnamed()):
            stop.check()
            spin()
        self.check()

    def probe(self, spin: Callable[[], None], stop: StopRequest,
              duration_s: float = PROBE_S) -> None:
        """Watch the graph for ``duration_s`` before the run's nodes exist (discovery of what
        is already there); the run keeps checking while its nodes connect and while it runs
        (:func:`_wait`, :func:`_supervise`)."""
        self._since = time.monotonic()
        end = self._since + duration_s
        while time.monotonic() < end:
            self.check()
            stop.check()
            spin()
        self.check()


class _InProcess(_Spinner):
    def __init__(self, executor, plant, procs: dict[str, subprocess.Popen]) -> None:
        self.executor, self.plant, self.procs = executor, plant, procs
        self.gate: tuple[Any, Any] | None = None
        """(node, subscription) that holds the lockstep plant's step 0 (one of its
        ``min_subscribers``); dropped once the loop has stepped, since it would only cost a
        callback per state from then on."""

    def check(self) -> None:
        for stem, proc in self.procs.items():
            if proc.poll() is not None:
                raise RunError(f'{stem} exited early with status {proc.returncode}')

    def spin(self) -> None:
        # spin_once returns after each event, so the supervisor's checks run once per batch
        # of SPIN_BATCH events (a lockstep step is ~10). (With rclpy 7.1.6 a wall timer +
        # spin_until_future_complete on the EventsExecutor stalled.)
        for _ in range(SPIN_BATCH):
            self.executor.spin_once(timeout_sec=0.01)
        if self.gate is not None and self.plant.core.plant.time_ns > 0:
            node, sub = self.gate
            node.destroy_subscription(sub)
            self.gate = None

    def sim_ns(self) -> int | None:
        return self.plant.core.plant.time_ns


def control_period_s(req: RunRequest) -> float:
    """The plant's ``dt_s`` in this run (parameter file and overrides)."""
    from fara_common.parameters import load_ros_params

    raw = req.overrides.get('plant', {}).get(
        'dt_s', load_ros_params(_config_dir(req) / 'plant.yaml').get('dt_s', 0.001))
    try:
        return float(raw)
    except (TypeError, ValueError):
        raise RunError(f'plant dt_s must be a number, got {raw!r}') from None


def run_in_process(req: RunRequest, progress: Callable[[float], None] | None,
                   stop: StopRequest, started: _Started) -> RunOutcome:
    """All four nodes on one executor in this process."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from fara_common.errors import DomainError
    from fara_common.ros.executor import freeze_heap, make_executor
    from fara_common.ros.startup import describe_startup_error

    context = Context()
    rclpy.init(context=context, args=[], domain_id=req.domain_id)
    executor = make_executor(context)
    nodes: list = []
    recorder = None
    procs: dict[str, subprocess.Popen] = {}
    sim_s = wall = 0.0
    try:
        probe = Node('fara_run_probe', context=context)
        nodes.append(probe)
        executor.add_node(probe)

        def own() -> dict[str, list[str]]:
            names: dict[str, list[str]] = {}
            for n in nodes:
                for p in n.publishers:
                    names.setdefault(p.topic_name, []).append(n.get_name())
            return names

        foreign = ForeignWatch(probe, own)
        foreign.probe(lambda: executor.spin_once(timeout_sec=0.05), stop)
        if req.recorder_process:
            env = dict(os.environ)
            if req.domain_id is not None:
                env['ROS_DOMAIN_ID'] = str(req.domain_id)
            procs['recorder'] = start_node_process(req, 'recorder', env)
        for info in NODES:
            if info.stem in procs:
                continue
            try:
                node = info.load_class()(context=context,
                                         cli_args=node_arguments(req, info.stem))
            except Exception as exc:
                line = describe_startup_error(exc)
                if line is None:
                    raise
                raise RunError(f'{info.executable}: {line}') from None
            nodes.append(node)
            executor.add_node(node)
        if req.standby:
            from fara_controller.nodes.law_nodes import law_node

            for law in req.standby:
                node = law_node(law, context=context, cli_args=standby_arguments(req, law))
                nodes.append(node)
                executor.add_node(node)
        by_node = {n.get_name(): n for n in nodes}
        recorder = by_node.get(BY_STEM['recorder'].executable)
        plant = by_node[BY_STEM['plant'].executable]
        freeze_heap()
        loop = _InProcess(executor, plant, procs)
        if recorder is not None:
            expected = set(published_topics(req, recorder.matched_publishers()))

            def not_ready() -> list[str]:  # held: /joint_states, made once the rest matched
                held = [f'{recorder.get_name()}: {t}'
                        for t, n in recorder.matched_publishers().items()
                        if t in expected and n < 1]
                return held + unmatched(nodes, expected)
        else:
            expected = set(published_topics(req, recorded_topics(req)))

            def not_ready() -> list[str]:
                loop.check()
                return unrecorded(nodes, expected)
        _wait(lambda: executor.spin_once(timeout_sec=0.02), lambda: not not_ready(),
              lambda: 'not connected: ' + ', '.join(not_ready()), stop, foreign)
        gate = Node('fara_run_gate', context=context)
        # raw: its messages are never looked at, so none is deserialized (~25 us a state)
        loop.gate = gate, gate.create_subscription(JointState, 'joint_states',
                                                   lambda _data: None, 1, raw=True)
        nodes.insert(0, gate)
        executor.add_node(gate)
        sim_s, wall = _supervise(req, loop, stop, progress, started, foreign)
        if req.mode == 'lockstep' and recorder is not None:
            _drain(executor, recorder)
        elif req.mode == 'lockstep':  # the last command and reference, then the recorder's share
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.02)
    finally:
        # In order, on this thread: close the bag, destroy the nodes (the plant's realtime
        # thread stops first), then the executor and the context.
        closing_error = None
        if recorder is not None:
            try:
                recorder.close()
            except DomainError as exc:
                closing_error = exc
        # plant first: a recorder process drains until its topics go quiet
        plant_node = next((n for n in nodes if n.get_name() == BY_STEM['plant'].executable),
                          None)
        if plant_node is not None:
            plant_node.stop_loop()
        failures = _stop(procs)
        for node in reversed(nodes):
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)
        if closing_error is not None:
            raise RunError(str(closing_error))
        if failures:
            raise RunError('; '.join(failures))
    counts = recorder.received_counts() if recorder is not None else bag_message_counts(req.bag)
    return RunOutcome(req.bag, sim_s, wall, counts)


def unrecorded(nodes: Iterable, topics: set[str]) -> list[str]:
    """``topic`` for every publisher of ``nodes`` on one of ``topics`` that has not matched
    the recorder's subscription yet (its subscriptions beyond those among ``nodes``)."""
    from collections import Counter

    local = Counter(s.topic_name for n in nodes for s in n.subscriptions)
    return [p.topic_name for n in nodes for p in n.publishers
            if p.topic_name in topics and p.get_subscription_count() < local[p.topic_name] + 1]


def bag_message_counts(bag: Path) -> dict[str, int]:
    """Messages per topic of a closed bag (its ``metadata.yaml``, read by rosbags)."""
    from rosbags.rosbag2 import Reader

    counts: dict[str, int] = {}
    with Reader(bag) as reader:
        for conn in reader.connections:
            counts[conn.topic] = counts.get(conn.topic, 0) + conn.msgcount
    return counts


def unmatched(nodes: Iterable, topics: set[str]) -> list[str]:
    """``node: topic`` for every subscription of ``nodes`` to one of ``topics`` that has not
    yet matched every publisher of that topic among ``nodes``."""
    from collections import Counter

    publishers = Counter(p.topic_name for n in nodes for p in n.publishers)
    return [f'{n.get_name()}: {s.topic_name}' for n in nodes for s in n.subscriptions
            if s.topic_name in topics and s.get_publisher_count() < publishers[s.topic_name]]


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


class _Processes(_Spinner):
    def __init__(self, executor, procs: dict[str, subprocess.Popen]) -> None:
        self.executor, self.procs = executor, procs
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self.count = 0

    def on_state(self, data: bytes) -> None:
        from fara_common.ros.messages import raw_stamp_ns

        ns = raw_stamp_ns(data)
        if ns is None:  # not a well-formed JointState: not the plant's
            return
        if self.first_ns is None:
            self.first_ns = ns
        self.last_ns = ns
        self.count += 1

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.05)

    def sim_ns(self) -> int | None:
        return self.last_ns

    def check(self) -> None:
        for stem, proc in self.procs.items():
            if proc.poll() is not None:
                raise RunError(f'{stem} exited early with status {proc.returncode}')


def start_node_process(req: RunRequest, stem: str, env: dict[str, str],
                       **popen: object) -> subprocess.Popen:
    """One node executable of the run, in a process group of its own (a Ctrl-C on the
    terminal reaches only ``fara run``, which stops the nodes in order), told to die with this
    process (``$FARA_PARENT_PID``: the node sets ``PR_SET_PDEATHSIG``). It starts with SIGINT
    and SIGTERM blocked until its handlers are installed, so a stop sent while it is still
    importing is handled, not a KeyboardInterrupt traceback."""
    info = BY_STEM[stem]
    cmd = [str(executable(info.package, info.executable)), *node_arguments(req, stem)]
    env = dict(env, **{PARENT_PID_ENV: str(os.getpid())})
    with blocked_signals():  # the child unblocks them once its handlers are installed
        return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env, process_group=0,
                                **popen)  # type: ignore[call-overload]


def watch_graph(req: RunRequest, monitor, watch: _Processes, stop: StopRequest,
                started: _Started, progress: Callable[[float], None] | None,
                foreign: ForeignWatch) -> tuple[float, float]:
    """Wait until the nodes (other processes) are connected, open the gate (the monitor's
    joint_states subscription is the plant's last ``min_subscribers``) and supervise the run
    (:func:`_supervise`). Shared by ``fara run --processes`` and ``fara_run_watch`` (the
    launch file's supervisor)."""
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    recording = req.bag is not None
    loop = ['/joint_states', '/disturbance_estimate', '/effort_controller/commands', '/clock']
    topics = published_topics(req, recorded_topics(req) if recording else loop)
    # The graph, not the matching, is visible from here: every recorded topic needs its
    # publisher and the recorder, and the loop's own links their subscribers too.
    extra = int(recording)
    standby = len(req.standby)
    loop_subscribers = {'/joint_states': 2 + extra + standby,
                        '/disturbance_estimate': 1 + extra + standby,
                        '/effort_controller/commands': 1 + extra}

    # The plant's gate counts /joint_states subscribers: this run's nodes must be among them
    # (an outside subscriber, e.g. a viewer, must not stand in for the recorder, which
    # subscribes /joint_states only once its other subscriptions matched: joint_states_last).
    gated = {BY_STEM[s].executable for s in ('observer', 'controller')}
    gated |= {f'fara_{law}' for law in req.standby}
    if recording:
        gated.add(BY_STEM['recorder'].executable)

    def missing() -> list[str]:
        names = {i.node_name for i in monitor.get_subscriptions_info_by_topic('/joint_states')}
        return [t for t in topics
                if not monitor.count_publishers(t)
                or monitor.count_subscribers(t) < loop_subscribers.get(t, 1)] + [
                    f'{n} on /joint_states' for n in sorted(gated - names)]

    def ready() -> bool:
        watch.check()
        return not missing()

    _wait(watch.spin, ready, lambda: 'no publisher or no subscriber on ' + ', '.join(missing()),
          stop, foreign)
    monitor.create_subscription(JointState, 'joint_states', watch.on_state,
                                qos_profile_sensor_data, raw=True)  # only the stamp is read
    return _supervise(req, watch, stop, progress, started, foreign)


def loop_publishers(req: RunRequest) -> dict[str, list[str]]:
    """Names of this run's nodes that may publish on :data:`LOOP_TOPICS` (a standby controller
    holds no command publisher until it is switched to; the names, not a count, so that it
    hides no foreign controller)."""
    plant = BY_STEM['plant'].executable
    commands = [BY_STEM['controller'].executable, *(f'fara_{law}' for law in req.standby)]
    return {'/joint_states': [plant], '/effort_controller/commands': commands,
            '/disturbance_estimate': [BY_STEM['observer'].executable],
            '/clock': [plant] if req.mode == 'lockstep' else []}


def start_standby_process(req: RunRequest, law: str, env: dict[str, str]) -> subprocess.Popen:
    """The standby controller node of ``law`` as a process (see :func:`start_node_process`)."""
    cmd = [str(executable('fara_controller', law)), *standby_arguments(req, law)]
    env = dict(env, **{PARENT_PID_ENV: str(os.getpid())})
    with blocked_signals():
        return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env, process_group=0)


def run_processes(req: RunRequest, progress: Callable[[float], None] | None,
                  stop: StopRequest, started: _Started) -> RunOutcome:
    """The four executables as separate processes, watched by a monitor node here."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    procs: dict[str, subprocess.Popen] = {}
    context = Context()
    rclpy.init(context=context, args=[], domain_id=req.domain_id)
    env = dict(os.environ)
    if req.domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(req.domain_id)
    monitor = Node('fara_run_monitor', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(monitor)
    watch = _Processes(executor, procs)
    failures: list[str] = []
    try:
        own = loop_publishers(req)
        foreign = ForeignWatch(monitor, lambda: own if procs else {})
        foreign.probe(watch.spin, stop)
        for info in NODES:
            procs[info.stem] = start_node_process(req, info.stem, env)
        for law in req.standby:
            procs[f'standby {law}'] = start_standby_process(req, law, env)
        sim_s, wall = watch_graph(req, monitor, watch, stop, started, progress, foreign)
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
    return RunOutcome(req.bag, sim_s, wall, {'/joint_states (seen by the monitor)': watch.count},
                      cpu)


def published_topics(req: RunRequest, recorded: Iterable[str]) -> list[str]:
    """The recorded topics that this run publishes (no /clock in realtime)."""
    return [t for t in recorded if not (t == '/clock' and req.mode != 'lockstep')]


def recorded_topics(req: RunRequest) -> list[str]:
    """Topics the recorder of this run records (its parameter file and overrides)."""
    from fara_bringup.nodes.recorder_node import topic_type
    from fara_common.parameters import load_ros_params

    values = load_ros_params(_config_dir(req) / 'recorder.yaml')
    return [topic_type(e)[0] for e in values.get('topics', [])]


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a live process (s), from /proc (Linux); NaN elsewhere."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return float('nan')


def _stop(procs: dict[str, subprocess.Popen], timeout_s: float = 30.0) -> list[str]:
    """SIGINT every process (plant first, recorder last, :data:`STOP_ORDER`), wait, kill what
    hangs; returns the failures. A node asked to stop exits 0."""
    failures = []
    order = [s for s in STOP_ORDER if s in procs]
    others = [s for s in procs if s not in order]  # standby controllers: with the controller
    at = order.index('controller') + 1 if 'controller' in order else len(order)
    for stem in order[:at] + others + order[at:]:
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
        if proc.returncode != 0:
            failures.append(f'{stem} exited with status {proc.returncode}')
    return failures


def run(req: RunRequest, processes: bool = False,
        progress: Callable[[float], None] | None = None) -> RunOutcome:
    """Carry out one run (see module docstring). SIGINT or SIGTERM during the run stop it in
    order and raise :class:`~fara_common.ros.signals.Interrupted` (the bag is closed). A run
    that fails or is stopped before its first step leaves no bag (nor the parents it made)."""
    os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    check_request(req)
    created = _make_parents(req.bag)
    started = _Started()
    try:
        with StopRequest() as stop:
            out = (run_processes if processes else run_in_process)(req, progress, stop,
                                                                   started)
    except BaseException:
        if not started.value:  # failed or stopped before the first step: leave nothing
            import shutil

            shutil.rmtree(req.bag, ignore_errors=True)
            if created is not None:
                shutil.rmtree(created, ignore_errors=True)
        raise
    from fara_bringup.analysis.integrity import bag_problems, lockstep_gaps

    found = bag_problems(req.bag)  # a bag mixing systems is no success (issue 8)
    if found:
        raise RunError(f'the bag {req.bag} is not one run of one system: {"; ".join(found)} '
                       '(another fara run on this ROS domain? use another ROS_DOMAIN_ID)')
    if req.mode == 'lockstep':  # every step 0..N of the loop's topics, or no success
        dt_ns = round(control_period_s(req) * 1e9)
        steps = -(-round(req.duration_s * 1e9) // dt_ns)  # the plant stops at t >= duration
        gaps = lockstep_gaps(req.bag, steps, dt_ns, set(recorded_topics(req)))
        if gaps:
            raise RunError(f'the bag {req.bag} misses part of the lockstep run: '
                           f'{"; ".join(gaps)}')
    return out
