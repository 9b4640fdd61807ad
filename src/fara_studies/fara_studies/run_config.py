"""Configuration of a whole run (plant, observer, controller) from the suite's config files."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from fara_controller.config import ControllerSetup, controller_setup
from fara_observer.config import ObserverSetup, observer_setup
from fara_sim.plant.config import PlantConfig
from fara_sim.plant.node_config import (
    PlantNodeConfig,
    plant_config,
    plant_node_config,
    plant_node_specs,
)
from fara_studies.config_files import read_config


@dataclass(frozen=True)
class RunConfig:
    """The three nodes' configurations for one run."""

    plant: PlantConfig
    plant_node: PlantNodeConfig
    observer: ObserverSetup
    """Gains and input handling, as the observer node gets them (a lockstep run and the offline
    loop use the same)."""
    controller: ControllerSetup
    raw: Mapping[str, Mapping[str, Any]]
    """The flat parameter values each node gets (``plant``, ``observer``, ``controller``)."""


def load_run_config(
    controller: str | None = None,
    q0_rad: Sequence[float] | None = None,
    config_dir: str | Path | None = None,
    encoder_bits: int | None = None,
) -> RunConfig:
    """Read ``config/{plant,observer,controller}.yaml``, override the law, the initial
    position and the encoder resolution if given, and validate everything (raises
    DomainError with the reason)."""
    def path(name: str) -> Path | None:
        return Path(config_dir) / f'{name}.yaml' if config_dir is not None else None

    plant_raw = dict(read_config('plant', path('plant')))
    obs_raw = dict(read_config('observer', path('observer')))
    ctl_raw = dict(read_config('controller', path('controller')))
    if controller is not None:
        ctl_raw['controller'] = controller
    if q0_rad is not None:
        plant_raw['q0_rad'] = [float(v) for v in q0_rad]
    if encoder_bits is not None:
        plant_raw['encoder_bits'] = int(encoder_bits)
    node_names = {s.name for s in plant_node_specs()}
    plant = plant_config({k: v for k, v in plant_raw.items() if k not in node_names})
    plant_node = plant_node_config({k: v for k, v in plant_raw.items() if k in node_names})
    return RunConfig(
        plant, plant_node, observer_setup(obs_raw), controller_setup(ctl_raw),
        {'plant': plant_raw, 'observer': obs_raw, 'controller': ctl_raw},
    )


def with_controller(cfg: RunConfig, controller: str) -> RunConfig:
    """The same run configuration with another law selected."""
    ctl_raw = dict(cfg.raw['controller'], controller=controller)
    setup = replace(cfg.controller, config=replace(cfg.controller.config, controller=controller))
    return RunConfig(cfg.plant, cfg.plant_node, cfg.observer, setup,
                     dict(cfg.raw, controller=ctl_raw))
