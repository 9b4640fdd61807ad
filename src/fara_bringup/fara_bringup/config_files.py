"""Locating and reading the suite's ``config/*.yaml`` (ROS 2 parameter files)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fara_bringup.registry import NODES
from fara_common.errors import DomainError
from fara_common.parameters import load_ros_params

CONFIG_FILES = {n.stem: n.config_file for n in NODES}
"""Parameter file of each node, in the config directory (from the node registry)."""


def config_dir() -> Path:
    """The config directory: the repository's ``config/`` (editable install) or the installed
    ``share/fara_bringup/config`` (colcon install)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / 'config'
        if (candidate / 'controller.yaml').is_file():
            return candidate
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory('fara_bringup')) / 'config'
        if (share / 'controller.yaml').is_file():
            return share
    except Exception:  # noqa: BLE001 - no ament index: fall through to the error
        pass
    raise DomainError('cannot find the config directory (config/controller.yaml)')


def config_path(node: str) -> Path:
    """Path of the parameter file of ``node`` ('plant', 'observer', 'controller', 'recorder')."""
    return config_dir() / CONFIG_FILES[node]


def read_config(node: str, path: str | Path | None = None) -> dict[str, Any]:
    """Flat parameters of ``node`` from ``path`` (default: the suite's config file)."""
    p = Path(path) if path is not None else config_path(node)
    if not p.is_file():
        raise DomainError(f'parameters file not found: {p}')
    return load_ros_params(p)
