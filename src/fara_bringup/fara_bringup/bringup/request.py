"""What one run is: its request, the checks it passes before any node starts, and the command
line each node gets (the parameters ``ros2 run`` / ``ros2 launch`` would give it).

Every node gets its parameter file and overrides on the command line, exactly as
``ros2 run <pkg> <exe> --ros-args --params-file config/<node>.yaml -p name:=value`` would;
:func:`run_parameters` is what a run sets on top of the files (the launch file passes the same
dict). The node list and the file names come from :mod:`fara_bringup.registry`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
import os
from pathlib import Path
from typing import Any

from fara_analysis.integrity import MIN_REAL_TIME_FACTOR
from fara_bringup.errors import BringupError
from fara_bringup.registry import BY_STEM, COMPOSED_STEMS, LAW_NODES
from fara_common import contract
from fara_common.parameters import load_ros_params
from fara_studies.config_files import config_dir as default_config_dir

MAX_DURATION_S = 600.0
"""Longest run accepted (simulated s in lockstep, wall s in realtime): 20 times the paper's
30 s. The bag grows by ~1 MB per simulated second, the offline loop keeps every step."""


class RunError(BringupError):
    """The run could not be carried out, or its data is not one complete run of one system."""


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
    """In-process runs: the recorder in a process of its own (its own interpreter and GIL;
    ``fara run --recorder-process``). Not the default: on this 2-core machine each message to
    another process costs the loop's thread more than the in-process recorder's raw take
    (docs/benchmarks.md)."""

    min_real_time_factor: float = MIN_REAL_TIME_FACTOR
    """Realtime: the run fails if it simulated less than this share of its wall time
    (``fara run --min-real-time-factor``; 0 accepts any; the default is the one ``fara
    analyze`` flags a bag on)."""

    composed: bool = False
    """Runs as processes: the observer and the controller in one process, ``fara_control``
    (:data:`fara_bringup.registry.COMPOSED`; ``fara run --processes --composed``), as on a
    robot."""

    @property
    def lockstep(self) -> bool:
        return self.mode == contract.LOCKSTEP

    @property
    def configs(self) -> Path:
        """The directory of the nodes' parameter files."""
        return Path(self.config_dir) if self.config_dir is not None else default_config_dir()

    def config_values(self, stem: str) -> dict[str, Any]:
        """The flat parameters of node ``stem``'s file."""
        return load_ros_params(self.configs / BY_STEM[stem].config_file)


@dataclass
class RunOutcome:
    """What happened."""

    bag: Path | None
    mode: str
    sim_time_s: float
    """Simulated time the plant reached (s)."""
    wall_time_s: float
    """Wall time from the first step to the end (s)."""
    recorded: dict[str, int]
    cpu_s: dict[str, float] = field(default_factory=dict)
    """CPU time (user + system, s) of each node process (``processes`` runs only)."""
    plant: dict[str, str] = field(default_factory=dict)
    """The plant's counters at the end (its /diagnostics keys): who commanded it, timeouts."""

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float('nan')


# --- checks before anything starts --------------------------------------------------------
def check_request(req: RunRequest) -> None:
    """Refuse a run that cannot start, before any node does."""
    check_settings(req)
    check_bag(req)


def check_launch_request(req: RunRequest) -> None:
    """What the launch file checks: the settings, and the bag if one is recorded."""
    check_settings(req)
    if req.bag is not None:
        check_bag(req)


def check_settings(req: RunRequest) -> None:
    """Mode, duration (one control step to :data:`MAX_DURATION_S`), standby laws."""
    if req.mode not in contract.MODES:
        raise RunError(f'mode must be {" or ".join(contract.MODES)}, got {req.mode!r}')
    if req.standby:
        bad = [law for law in req.standby if law not in LAW_NODES]
        if bad or req.controller in req.standby or len(set(req.standby)) < len(req.standby):
            raise RunError(f'standby laws must be distinct laws of {", ".join(LAW_NODES)} '
                           f'other than the active {req.controller}, got '
                           f'{",".join(req.standby)}')
    if not 0 <= req.min_real_time_factor <= 1:  # also refuses NaN
        raise RunError('the least real-time factor must lie in [0, 1] (0: accept any), got '
                       f'{req.min_real_time_factor}')
    if not 0 < req.duration_s <= MAX_DURATION_S:  # also refuses NaN
        raise RunError(f'duration must lie in (0, {MAX_DURATION_S:g}] s, got {req.duration_s}')
    dt_s = control_period_s(req)
    if req.duration_s < dt_s:
        raise RunError(f'duration must be at least one control step (dt_s = {dt_s:g} s), got '
                       f'{req.duration_s:g} s')


def check_bag(req: RunRequest) -> None:
    """The bag directory must not exist and its parent must be creatable."""
    if req.bag is None:
        raise RunError('a run of fara run records a bag: give its directory')
    if req.bag.exists() or req.bag.is_symlink():
        raise RunError(f'bag directory {req.bag} already exists; choose a new one')
    for parent in req.bag.parents:
        if parent.exists():
            if not parent.is_dir():
                raise RunError(f'cannot create {req.bag}: {parent} is not a directory')
            if not os.access(parent, os.W_OK | os.X_OK):
                raise RunError(f'cannot create {req.bag}: {parent} is not writable')
            break


# --- what the parameter files say --------------------------------------------------------
def control_period_s(req: RunRequest) -> float:
    """The plant's ``dt_s`` in this run (parameter file and overrides)."""
    raw = req.overrides.get('plant', {}).get('dt_s', req.config_values('plant').get('dt_s', 0.001))
    try:
        return float(raw)
    except (TypeError, ValueError):
        raise RunError(f'plant dt_s must be a number, got {raw!r}') from None


def recorder_log_time(req: RunRequest) -> object:
    """The recorder's ``log_time`` in this run (its parameter file and overrides)."""
    return req.overrides.get('recorder', {}).get(
        'log_time', req.config_values('recorder').get('log_time'))


def recorded_topics(req: RunRequest) -> list[str]:
    """Topics the recorder of this run records (its parameter file and overrides)."""
    from fara_recorder.config import topic_type

    return [topic_type(e)[0] for e in req.config_values('recorder').get(
        'topics', list(contract.TOPIC_TYPES))]


def published_topics(req: RunRequest, recorded: Iterable[str]) -> list[str]:
    """The recorded topics that this run publishes (no /clock in realtime)."""
    return [t for t in recorded if not (t == contract.CLOCK.name and not req.lockstep)]


def loop_publishers(req: RunRequest) -> dict[str, list[str]]:
    """Names of this run's nodes that may publish on the loop topics (a standby controller
    holds no command publisher until it is switched to; the names, not a count, so that they
    hide no foreign controller)."""
    out = {}
    for name in contract.LOOP_TOPICS:
        pub = contract.BY_NAME[name].publisher
        out[name] = controller_nodes(req) if pub == contract.CONTROLLER_NODE else [pub]
    if not req.lockstep:
        out[contract.CLOCK.name] = []  # no /clock in realtime
    return out


def controller_nodes(req: RunRequest) -> list[str]:
    """The controller nodes of this run (the plant follows their commands only)."""
    return [contract.CONTROLLER_NODE, *(LAW_NODES[law].node_name for law in req.standby)]


def gate_readers(req: RunRequest) -> list[str]:
    """The nodes of this run that subscribe /joint_states: the plant's step 0 waits for each
    by name (the gate node last)."""
    names = [contract.OBSERVER_NODE, *controller_nodes(req)]
    if req.bag is not None:
        names.append(contract.RECORDER_NODE)
    return [*names, contract.GATE_NODE]


# --- each node's command line -------------------------------------------------------------
def run_parameters(req: RunRequest, stem: str, one_process: bool = False
                   ) -> dict[str, bool | int | float | str | list[str]]:
    """The parameters a run sets on node ``stem`` on top of its parameter file (typed values;
    the launch file passes the same dict; ``one_process``: the nodes share this process's
    executor). Overrides of ``req`` are not included."""
    params: dict[str, bool | int | float | str | list[str]] = {}
    if stem == 'plant':
        params['mode'] = req.mode
        if one_process and not req.lockstep:  # the chain runs between two steps
            params['pacing'] = 'executor'  # (fara_sim.pacing; bench/realtime_pacing.py)
        params['min_subscribers'] = len(gate_readers(req))
        params['gate_node'] = contract.GATE_NODE  # step 0 (realtime: the loop) waits for it
        params['command_sources'] = controller_nodes(req)
        if req.lockstep:
            params['stop_after_s'] = float(req.duration_s)
            if req.bag is not None and recorder_log_time(req) == 'clock':
                # the recorder's log times are its node clock: /clock with every state, or
                # up to clock_period_s / dt_s states would share one (an override still wins)
                params['clock_period_s'] = control_period_s(req)
    elif stem == 'recorder':
        # Its log time is the system clock at reception unless log_time = clock: only then
        # does it need the simulated clock (no /clock callback otherwise).
        params['use_sim_time'] = req.lockstep and recorder_log_time(req) == 'clock'
        params['bag_path'] = str(req.bag)
        if req.lockstep:  # the plant's gate waits for /joint_states: the recorder's last one
            params['joint_states_last'] = True  # (it waits for /clock too: lockstep only)
    else:
        params['use_sim_time'] = req.lockstep and BY_STEM[stem].sim_time
    if stem == 'controller':
        params['controller'] = req.controller
    return params


def _ros_value(value: bool | int | float | str | list[str]) -> str:
    """A parameter value as ``-p name:=VALUE`` text (YAML, as rcl parses it)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return '[' + ', '.join(_ros_value(v) for v in value) + ']'
    return str(value)


def _arguments(config_file: Path, params: dict[str, str]) -> list[str]:
    args = ['--ros-args', '--params-file', str(config_file)]
    for name, value in params.items():
        args += ['-p', f'{name}:={value}']
    return args


def node_arguments(req: RunRequest, stem: str, one_process: bool = False) -> list[str]:
    """``--ros-args`` of one node for this run (``one_process``: see :func:`run_parameters`)."""
    params = {k: _ros_value(v) for k, v in run_parameters(req, stem, one_process).items()}
    params.update(req.overrides.get(stem, {}))
    return _arguments(req.configs / BY_STEM[stem].config_file, params)


def composed_arguments(req: RunRequest, extra_files: Iterable[str] = (),
                       overrides: dict[str, str] | None = None) -> list[str]:
    """``--ros-args`` of the composed process (:data:`fara_bringup.registry.COMPOSED_STEMS`):
    the parameter files of both nodes (each file names its node), then ``extra_files`` (a
    launch's ``params_file``), and the run's ``-p`` of both, which reach both nodes (each takes
    what it declares), with ``overrides`` on top; a name both are given different values for
    cannot be set this way (a :class:`RunError`)."""
    params: dict[str, str] = {}
    for stem in COMPOSED_STEMS:
        mine = {k: _ros_value(v) for k, v in run_parameters(req, stem).items()}
        mine.update(req.overrides.get(stem, {}))
        mine.update(overrides or {})
        for name, value in mine.items():
            if params.setdefault(name, value) != value:
                raise RunError(f'the composed process cannot give {name} two values '
                               f'({params[name]} and {value}): set it in a parameter file')
    args = ['--ros-args']
    for stem in COMPOSED_STEMS:
        args += ['--params-file', str(req.configs / BY_STEM[stem].config_file)]
    for path in extra_files:
        args += ['--params-file', str(path)]
    for name, value in params.items():
        args += ['-p', f'{name}:={value}']
    return args


def standby_arguments(req: RunRequest, law: str) -> list[str]:
    """``--ros-args`` of the standby controller node of ``law`` (the controller's parameter
    file; its law is fixed by the node itself)."""
    return _arguments(req.configs / LAW_NODES[law].config_file,
                      {'use_sim_time': _ros_value(req.lockstep), 'active': 'false'})
