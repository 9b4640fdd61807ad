"""Every executable of the suite, written once: package, console script, node, parameters.

``fara run`` (in one process, as processes, composed), the config file lookup, the parameter docs,
the launch file, the ``--standby`` choices and the tests read this table. The ``console_scripts``
of each package's ``setup.py`` cannot import it, so ``test/bringup/test_registry.py`` checks that
they are exactly :func:`console_scripts` (both ways). Node names come from
:mod:`fara_common.contract`. No ROS import.
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import importlib
from typing import Any

from fara_common import contract
from fara_controller.laws import LAWS


def _resolve(ref: str) -> Any:
    module, _, attr = ref.partition(':')
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True)
class NodeInfo:
    """One node executable of the suite."""

    stem: str
    """Short name: ``plant``, ``observer``, ``controller``, ``recorder``, or a law (the
    per-law controller nodes)."""
    package: str
    executable: str
    """Console script, ``lib/<package>/<executable>`` of a colcon install."""
    node_name: str
    main: str
    """``module:function`` of the console script."""
    node: str
    """``module:callable`` that builds the node: ``callable(context=..., cli_args=...)``."""
    specs: str
    """``module:function`` returning the node's declared parameters (its ``--help``, the
    parameter docs and its config file)."""
    config_stem: str
    """The node's parameter file is ``config/<config_stem>.yaml`` (the per-law nodes share
    the controller's)."""
    sim_time: bool
    """Runs on ``/clock`` in lockstep (``use_sim_time``). The recorder does only with
    ``log_time: clock`` (decided per run)."""
    law: str | None = None
    """A per-law controller node's law: ``node`` and ``specs`` take it as their argument."""
    arguments: tuple[str, ...] = ()
    """Arguments the executable needs before ``--ros-args`` (a plug-in law's node is
    ``fara_controller --controller LAW``)."""

    @property
    def config_file(self) -> str:
        return f'{self.config_stem}.yaml'

    @property
    def entry_point(self) -> str:
        """The ``setup.py`` console script line."""
        return f'{self.executable} = {self.main}'

    def load_node(self) -> Any:
        """The node's class or factory (imports rclpy and the node's package)."""
        make = _resolve(self.node)
        return make if self.law is None else functools.partial(make, self.law)

    def param_specs(self) -> list:
        """The node's declared parameters (:class:`~fara_common.parameters.ParamSpec`)."""
        specs = _resolve(self.specs)
        return list(specs() if self.law is None else specs(self.law))


RECORDER = NodeInfo('recorder', 'fara_recorder', contract.RECORDER_NODE, contract.RECORDER_NODE,
                    'fara_recorder.nodes.recorder_node:main',
                    'fara_recorder.nodes.recorder_node:RecorderNode',
                    'fara_recorder.nodes.recorder_node:recorder_specs', 'recorder', False)
OBSERVER = NodeInfo('observer', 'fara_observer', contract.OBSERVER_NODE, contract.OBSERVER_NODE,
                    'fara_observer.nodes.observer_node:main',
                    'fara_observer.nodes.observer_node:ObserverNode',
                    'fara_observer.config:observer_specs', 'observer', True)
CONTROLLER = NodeInfo('controller', 'fara_controller', contract.CONTROLLER_NODE,
                      contract.CONTROLLER_NODE, 'fara_controller.nodes.law_nodes:controller_main',
                      'fara_controller.nodes.controller_node:ControllerNode',
                      'fara_controller.config:controller_specs', 'controller', True)
PLANT = NodeInfo('plant', 'fara_sim', contract.PLANT_NODE, contract.PLANT_NODE,
                 'fara_sim.nodes.plant_node:main', 'fara_sim.nodes.plant_node:PlantNode',
                 'fara_sim.plant.node_config:all_plant_specs', 'plant', False)

NODES: tuple[NodeInfo, ...] = (RECORDER, OBSERVER, CONTROLLER, PLANT)
"""The nodes of a run, in start order: the recorder first (it must see step 0), the plant last
(it starts the loop)."""

def _law_node(law: str) -> NodeInfo:
    own = LAWS[law].command.__module__.startswith('fara_controller.laws.')
    return NodeInfo(law, 'fara_controller', law if own else CONTROLLER.executable,
                    contract.law_node_name(law),
                    'fara_controller.nodes.law_nodes:main' if own else CONTROLLER.main,
                    'fara_controller.nodes.law_nodes:law_node',
                    'fara_controller.nodes.law_nodes:law_node_specs', 'controller', True,
                    law=law, arguments=() if own else ('--controller', law))


LAW_NODES: dict[str, NodeInfo] = {law: _law_node(law) for law in LAWS}
"""One controller node per law (``ros2 run fara_controller <law>``, or ``fara_controller
--controller <law>`` for a law of another package: node ``fara_<law>``, its law fixed): the laws
``fara run --standby`` accepts."""

COMPOSED_PROC = 'control'
"""The key of the composed process (:data:`COMPOSED`) among a process run's processes."""

STOP_ORDER: tuple[str, ...] = ('plant', 'controller', COMPOSED_PROC, 'observer', 'recorder')
"""Stems in the order a run stops them, and :data:`COMPOSED_PROC`: the source of the loop
first, the recorder last (the standby controllers stop with the controller)."""

BY_STEM: dict[str, NodeInfo] = {n.stem: n for n in NODES}

COMPOSED = ('fara_controller', 'fara_control', 'fara_controller.nodes.composed:main')
"""``(package, console script, module:function)`` of the composed executable: the observer and
a controller node in one process (on a robot, or ``fara run --processes --composed``)."""
COMPOSED_STEMS = ('observer', 'controller')
"""The nodes of a run that :data:`COMPOSED` runs in one process."""

TOOLS: tuple[tuple[str, str, str], ...] = (
    ('fara_bringup', 'fara', 'fara_bringup.cli:main'),
    ('fara_bringup', contract.RUN_WATCH_NODE, 'fara_bringup.nodes.run_watch:main'),
    ('fara_analysis', 'fara_analyze', 'fara_analysis.command:main'),
    COMPOSED,
)
"""``(package, console script, module:function)`` of the executables that are not one node of
a run: the ``fara`` command, the launch file's run watch, ``fara analyze`` as a program of its
own (no ROS) and the composed executable."""

PARAMETER_NODES: tuple[NodeInfo, ...] = (PLANT, OBSERVER, CONTROLLER, RECORDER)
"""The nodes whose parameters are documented and have a config file, in the docs' order."""


def console_scripts(package: str) -> set[str]:
    """The ``console_scripts`` lines the registry gives ``package``'s ``setup.py``."""
    nodes = (*NODES, *(n for n in LAW_NODES.values() if not n.arguments))
    return ({n.entry_point for n in nodes if n.package == package}
            | {f'{exe} = {main}' for pkg, exe, main in TOOLS if pkg == package})
