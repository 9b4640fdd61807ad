"""Declared configuration of the plant node itself (how it runs, not what it simulates).

The simulated arm is :class:`fara_sim.plant.config.PlantConfig`; this dataclass holds the
parameters of the ROS node ``fara_plant`` on top of it. No ROS import here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fara_common.contract import CONTROLLER_NODES, LOCKSTEP, MODES
from fara_common.limits import DAMPING_MAX_NMS
from fara_common.parameters import (
    ParamSpec,
    build,
    check_fields,
    derived,
    param,
    reject_unknown,
    specs,
)
from fara_sim.plant.config import PlantConfig

PACINGS = ('thread', 'executor')
"""Realtime pacing of the plant: a loop thread of its own
(:class:`fara_sim.pacing.FixedRateThread`) or a timer on its executor
(:class:`fara_sim.pacing.TimerTicks`)."""

PLANT_READ_ONLY = tuple(s.name for s in specs(PlantConfig) if s.read_only)
"""Plant parameters fixed for the life of the node: the time base and the initial state
(declared ``read_only`` in :class:`PlantConfig`)."""


@dataclass(frozen=True)
class PlantNodeConfig:
    """How ``fara_plant`` runs."""

    mode: str = param(
        LOCKSTEP,
        'lockstep: step k -> k+1 once the command for step k arrived, publishes /clock; '
        'realtime: wall-clock fixed rate with zero-order hold on the latest command',
        choices=MODES,
        read_only=True,
    )
    command_timeout_s: float = param(
        0.1,
        'time without a valid command after which the plant reports a timeout (lockstep: wall '
        'time, then it re-publishes the current state; realtime: its own time, steps of dt_s, '
        'then it applies the safe torque)',
        unit='s', low=1e-3, high=3600.0,
    )
    publish_truth: bool = param(
        True, 'publish the ground-truth lumped uncertainty on /disturbance_truth'
    )
    min_subscribers: int = param(
        0, 'publish step 0 (realtime: start the loop) only once the joint_states publisher has '
        'matched at least this many subscribers, and every subscriber the graph shows (fara '
        'run sets it to the number of its nodes that subscribe)', low=0, high=1000,
    )
    command_sources: list[str] = param(
        list(CONTROLLER_NODES), 'the node names (in the plant\'s namespace) whose commands the '
        'lockstep plant follows (fara_* stands for every fara_<law> node); a command while any '
        'other publisher is matched on the command topic is dropped (counted, ERROR). fara run '
        'gives its own controller nodes',
        length=(1, 64), read_only=True,
    )
    gate_node: str = param(
        '', 'publish step 0 (realtime: start the loop) only once a node of this name subscribes '
        "joint_states (fara run's gate node, which subscribes once the run's recorder, observer "
        'and controller are connected, each checked by name: outside viewers cannot stand in '
        "for them); '' = no such condition", read_only=True,
    )
    stop_after_s: float = param(
        0.0, 'lockstep: stop stepping once the simulated time reaches this (0: run until shut '
        'down); the last state stays published', unit='s', low=0.0, high=1e9,
    )
    clock_period_s: float = param(
        0.01, 'lockstep: /clock is published with the first state of every window of this '
        'many simulated seconds (0.01 = 100 Hz; dt_s or less = with every state), as '
        'gazebo_ros publishes /clock at a set rate rather than every step: the observer and '
        'controller read their clock only for /diagnostics stamps, a recorder only with '
        'log_time = clock (fara run then sets dt_s), and each /clock message costs each of '
        'them a callback', unit='s', low=1e-6, high=10.0,
    )
    safe_damping_nms: list[float] = param(
        [5.0, 5.0, 5.0],
        'joint damping D of the safe torque G_c(q) - D qd applied after a timeout',
        unit='N m s/rad', low=0.0, high=DAMPING_MAX_NMS,
    )
    pacing: str = param(
        'thread', "realtime: what paces the steps: 'thread', a loop thread of its own against "
        "absolute deadlines (SCHED_FIFO with realtime_priority; a plant process of its own); "
        "'executor', a steady timer on the node's executor, so that in one process the "
        "observer's and controller's answers to a state run before the next step (fara run "
        'sets it in one process: bench/realtime_pacing.py)',
        choices=PACINGS, read_only=True,
    )
    realtime_priority: int = param(
        0, 'realtime: SCHED_FIFO priority of the loop thread (1-99, as ros2_control\'s '
        'controller manager runs its loop); 0 = the normal scheduler; give the observer and '
        'controller the same, or they fall behind a punctual plant; without the permission '
        '(CAP_SYS_NICE or an rtprio limit) the loop warns and runs on the normal scheduler; '
        'pacing executor: not applied',
        low=0, high=99, read_only=True,
    )

    def __post_init__(self) -> None:
        check_fields(self)


def plant_specs() -> list[ParamSpec]:
    """The simulated arm's parameters (:class:`PlantConfig`)."""
    return specs(PlantConfig)


def plant_config(values: Mapping[str, Any]) -> PlantConfig:
    """Validate flat plant parameter ``values`` (the plant is built once with them, so every
    rule of :class:`~fara_sim.plant.plant.Plant` holds too); raises DomainError."""
    reject_unknown(values, plant_specs(), 'plant')
    config = build(PlantConfig, values)
    derived('plant', config.build)
    return config


def plant_node_specs() -> list[ParamSpec]:
    """The node's own parameters (:class:`PlantNodeConfig`)."""
    return specs(PlantNodeConfig)


def all_plant_specs() -> list[ParamSpec]:
    """Every parameter of the plant node: the arm's, then the node's own."""
    return plant_specs() + plant_node_specs()


def plant_node_config(values: Mapping[str, Any]) -> PlantNodeConfig:
    """Validate flat node parameter ``values``; raises DomainError with the reason."""
    return build(PlantNodeConfig, values)
