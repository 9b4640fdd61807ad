"""Declared configuration of the plant node itself (how it runs, not what it simulates).

The simulated arm is :class:`fara_sim.plant.config.PlantConfig`; this dataclass holds the
parameters of the ROS node ``fara_plant`` on top of it. No ROS import here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fara_common.errors import DomainError
from fara_common.mathutil import as_vector, require_positive
from fara_common.model.robot import N_JOINTS
from fara_common.parameters import ParamSpec, build, param, specs
from fara_sim.plant.config import PlantConfig

MODES = ('lockstep', 'realtime')

PLANT_READ_ONLY = ('dt_s', 'q0_rad', 'qd0_rad_s')
"""Plant parameters fixed for the life of the node: the time base and the initial state."""


@dataclass(frozen=True)
class PlantNodeConfig:
    """How ``fara_plant`` runs."""

    mode: str = param(
        'lockstep',
        'lockstep: step k -> k+1 once the command for step k arrived, publishes /clock; '
        'realtime: wall-clock fixed rate with zero-order hold on the latest command',
        choices=MODES,
        read_only=True,
    )
    command_timeout_s: float = param(
        0.1,
        'wall time without a valid command after which the plant reports a timeout '
        '(lockstep: re-publishes the current state; realtime: applies the safe torque)',
        unit='s', low=1e-3, high=3600.0,
    )
    publish_truth: bool = param(
        True, 'publish the ground-truth lumped uncertainty on /disturbance_truth'
    )
    min_subscribers: int = param(
        0, 'lockstep: publish step 0 only once joint_states has at least this many subscribers '
        '(fara run sets it to the number of nodes it starts, so nothing misses step 0)',
        low=0, high=1000,
    )
    stop_after_s: float = param(
        0.0, 'lockstep: stop stepping once the simulated time reaches this (0: run until shut '
        'down); the last state stays published', unit='s', low=0.0, high=1e9,
    )
    safe_damping_nms: list[float] = param(
        [5.0, 5.0, 5.0],
        'joint damping D of the safe torque G_c(q) - D qd applied after a timeout (>= 0)',
        unit='N m s/rad', low=0.0,
    )

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise DomainError(f'mode must be one of {", ".join(MODES)}, got {self.mode!r}')
        require_positive('command_timeout_s', self.command_timeout_s)
        d = as_vector(self.safe_damping_nms, N_JOINTS, 'safe_damping_nms')
        if min(d) < 0:
            raise DomainError('safe_damping_nms must be >= 0 for every joint')


def plant_specs() -> list[ParamSpec]:
    """The simulated arm's parameters (:class:`PlantConfig`)."""
    return specs(PlantConfig)


def plant_config(values: Mapping[str, Any]) -> PlantConfig:
    """Validate flat plant parameter ``values``; raises DomainError with the reason."""
    unknown = sorted(set(values) - {s.name for s in plant_specs()})
    if unknown:
        raise DomainError(f'unknown plant parameter(s): {", ".join(unknown)}')
    return build(PlantConfig, values)


def plant_node_specs() -> list[ParamSpec]:
    """The node's own parameters (:class:`PlantNodeConfig`)."""
    return specs(PlantNodeConfig)


def plant_node_config(values: Mapping[str, Any]) -> PlantNodeConfig:
    """Validate flat node parameter ``values``; raises DomainError with the reason."""
    return build(PlantNodeConfig, values)
