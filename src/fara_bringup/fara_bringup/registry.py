"""The nodes of the suite, written once: package, executable, node class, parameter file.

``fara run`` (both ways), the config file lookup, the launch file and the tests read this
table; the ``console_scripts`` of each package's ``setup.py`` cannot import it, so
``test/bringup/test_registry.py`` checks that they name the same entry points. No ROS import.
"""

from __future__ import annotations

from dataclasses import dataclass
import importlib


@dataclass(frozen=True)
class NodeInfo:
    """One node executable of the suite."""

    stem: str
    """Short name: the parameter file is ``config/<stem>.yaml``."""
    package: str
    executable: str
    """Console script / ``lib/<package>/<executable>``; also the node's name."""
    module: str
    node_class: str
    sim_time: bool
    """Runs on ``/clock`` in lockstep (``use_sim_time``). The recorder does only with
    ``log_time: clock`` (decided per run in :mod:`fara_bringup.bringup`)."""

    @property
    def config_file(self) -> str:
        return f'{self.stem}.yaml'

    @property
    def entry_point(self) -> str:
        """``setup.py`` console script line."""
        return f'{self.executable} = {self.module}:main'

    def load_class(self) -> type:
        """The node class (imports rclpy and the node's package)."""
        return getattr(importlib.import_module(self.module), self.node_class)


NODES: tuple[NodeInfo, ...] = (
    NodeInfo('recorder', 'fara_bringup', 'fara_recorder', 'fara_bringup.nodes.recorder_node',
             'RecorderNode', False),
    NodeInfo('observer', 'fara_observer', 'fara_observer',
             'fara_observer.nodes.observer_node', 'ObserverNode', True),
    NodeInfo('controller', 'fara_controller', 'fara_controller',
             'fara_controller.nodes.controller_node', 'ControllerNode', True),
    NodeInfo('plant', 'fara_sim', 'fara_plant', 'fara_sim.nodes.plant_node', 'PlantNode',
             False),
)
"""In start order: the recorder first (it must see step 0), the plant last (it starts the
loop)."""

STOP_ORDER: tuple[str, ...] = ('plant', 'controller', 'observer', 'recorder')
"""Stems in the order a run stops them: the source of the loop first, the recorder last."""

BY_STEM: dict[str, NodeInfo] = {n.stem: n for n in NODES}
STEMS: tuple[str, ...] = tuple(BY_STEM)
