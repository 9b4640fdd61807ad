"""What the launch files start, as plain data (no ``launch`` import): the launch files turn
each :class:`Launched` into a ``launch_ros`` ``Node`` action, the tests check it.

Both launch files take ``namespace`` (every node of the launch in it: its topics, its node
names; ``/diagnostics`` and ``/clock`` stay global), ``params_file`` (a parameter file of the
user's, read after each node's ``config/<node>.yaml``: a ``/**:`` section reaches every node,
a node's name its own) and ``use_sim_time`` (empty: what the run needs; ``true``/``false``: the
observer's and the controller's).

* ``fara.launch.py`` (:func:`run_nodes`): the run of ``fara run --processes``: the nodes of
  :data:`fara_bringup.registry.NODES` with :func:`fara_bringup.bringup.run_parameters`, and
  ``fara_run_watch``. In a namespace the recorder (whose topics are absolute) is remapped to
  the namespaced loop topics; the bag records them under the contract's names.
* ``robot.launch.py`` (:func:`robot_nodes`): the observer and the controller (or both in one
  process, ``fara_control``) for a robot or another simulator that publishes
  ``joint_states`` and takes ``effort_controller/commands``: no plant, no recorder, no
  supervisor; ``use_sim_time`` false unless given.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fara_bringup.bringup.request import (
    RunError,
    RunRequest,
    check_launch_request,
    composed_arguments,
    run_parameters,
)
from fara_bringup.registry import BY_STEM, COMPOSED, COMPOSED_STEMS, NODES
from fara_common import contract
from fara_controller.laws import LAWS

RECORDER_SIGTERM_TIMEOUT_S = '30'
"""The recorder may need a few seconds to write a long bag's summary after the SIGINT."""
SIM_TIME_STEMS = ('observer', 'controller')
"""The nodes whose ``use_sim_time`` the launch argument sets."""


@dataclass(frozen=True)
class Launched:
    """One process of a launch: the keywords of its ``launch_ros.actions.Node``."""

    package: str
    executable: str
    name: str | None = None
    """The node's name (None: the process names its nodes itself: ``fara_control``'s two, the
    watch and its gate node; launch_ros renames every node of the process to ``name``)."""
    parameters: list[Any] = field(default_factory=list)
    """Parameter files (str) and dicts, in the order they apply."""
    arguments: list[str] = field(default_factory=list)
    namespace: str = ''
    remappings: list[tuple[str, str]] = field(default_factory=list)
    sigterm_timeout: str | None = None
    """How long launch waits after SIGINT before SIGTERM (None: its default)."""

    def node_kwargs(self) -> dict[str, Any]:
        """The keywords of the ``Node`` action (only those that are set)."""
        out: dict[str, Any] = {'package': self.package, 'executable': self.executable,
                               'output': 'screen'}
        for key in ('name', 'parameters', 'arguments', 'namespace', 'remappings',
                    'sigterm_timeout'):
            value = getattr(self, key)
            if value:
                out[key] = value
        return out


def namespace_of(text: str) -> str:
    """The namespace argument as an absolute name (``''``: the root; ``arm``: ``/arm``);
    RunError for one that is no ROS name."""
    text = text.strip().rstrip('/')
    if not text:
        return ''
    ns = text if text.startswith('/') else f'/{text}'
    parts = ns[1:].split('/')
    if not all(p and (p[0].isalpha() or p[0] == '_') and
               all(c.isalnum() or c == '_' for c in p) for p in parts):
        raise RunError(f'namespace must be a ROS name (letters, digits and _, parts separated '
                       f'by /, not starting with a digit), got {text!r}')
    return ns


def sim_time_of(text: str) -> bool | None:
    """The ``use_sim_time`` argument: None (empty: as the run needs), True or False."""
    value = text.strip().lower()
    if value in ('', 'auto'):
        return None
    if value in ('true', '1'):
        return True
    if value in ('false', '0'):
        return False
    raise RunError(f'use_sim_time must be true, false or empty (as the run needs), got {text!r}')


def params_file_of(text: str) -> str | None:
    """The ``params_file`` argument: None if empty, else the path of a file that exists."""
    if not text.strip():
        return None
    path = Path(text).expanduser()
    if not path.is_file():
        raise RunError(f'params_file {text}: no such file or directory')
    return str(path)


def _recorder_remappings(ns: str) -> list[tuple[str, str]]:
    """In namespace ``ns``: the recorder's absolute topics remapped to the run's."""
    return [(t.name, f'{ns}/{t.node_name}') for t in contract.RECORDED
            if ns and not t.global_name]


def run_nodes(req: RunRequest, config: Path, namespace: str = '', params_file: str = '',
              use_sim_time: str = '') -> list[Launched]:
    """What ``fara.launch.py`` starts for ``req`` (see module docstring), the watch last."""
    check_launch_request(req)
    ns = namespace_of(namespace)
    extra = params_file_of(params_file)
    sim = sim_time_of(use_sim_time)
    files = [extra] if extra else []
    out = []

    if req.composed:  # observer and controller: one process, the same arguments as fara run's
        out.append(_composed(req, files, sim, ns))
    for info in NODES:
        if (info.stem == 'recorder' and req.bag is None) or (
                req.composed and info.stem in COMPOSED_STEMS):
            continue
        recorder = info.stem == 'recorder'
        out.append(Launched(
            info.package, info.executable, info.node_name,
            parameters=[str(config / info.config_file), *files, _params(req, info.stem, sim)],
            namespace=ns, remappings=_recorder_remappings(ns) if recorder else [],
            sigterm_timeout=RECORDER_SIGTERM_TIMEOUT_S if recorder else None))
    # no name for the watch: launch_ros renames with a process-wide remap (-r __node:=), which
    # would rename its gate node too, and the plant waits for the gate by its name
    out.append(Launched(
        'fara_bringup', contract.RUN_WATCH_NODE,
        arguments=['--mode', req.mode, '--duration', repr(req.duration_s)]
        + ([] if req.bag is not None else ['--no-recorder']), namespace=ns))
    return out


def robot_nodes(controller: str, config: Path, namespace: str = '', params_file: str = '',
                use_sim_time: str = '', composed: bool = False) -> list[Launched]:
    """What ``robot.launch.py`` starts (see module docstring): the parameters a realtime run
    gives the observer and the controller (the wall clock: ``use_sim_time`` false unless
    given; the law; ``pairing: auto`` then pairs each state with the newest estimate)."""
    if controller not in LAWS:
        raise RunError(f'controller must be one of {", ".join(LAWS)}, got '
                       f'{controller!r}')
    ns = namespace_of(namespace)
    extra = params_file_of(params_file)
    sim = sim_time_of(use_sim_time)
    files = [extra] if extra else []
    req = RunRequest(controller, contract.REALTIME, 1.0, None, config_dir=config)
    if composed:
        return [_composed(req, files, sim, ns)]
    return [Launched(BY_STEM[stem].package, BY_STEM[stem].executable, BY_STEM[stem].node_name,
                     parameters=[str(config / BY_STEM[stem].config_file), *files,
                                 _params(req, stem, sim)], namespace=ns)
            for stem in COMPOSED_STEMS]


def _params(req: RunRequest, stem: str, sim: bool | None) -> dict[str, Any]:
    """The run's parameters of node ``stem``, ``use_sim_time`` as the argument says."""
    values = run_parameters(req, stem)
    if sim is not None and stem in SIM_TIME_STEMS:
        values['use_sim_time'] = sim
    return values


def _composed(req: RunRequest, files: list[str], sim: bool | None, ns: str) -> Launched:
    package, executable, _ = COMPOSED
    overrides = None if sim is None else {'use_sim_time': 'true' if sim else 'false'}
    return Launched(package, executable, arguments=composed_arguments(req, files, overrides),
                    namespace=ns)
