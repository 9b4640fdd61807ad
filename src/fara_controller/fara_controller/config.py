"""Declared configuration of the controller: which law, its gains, limits and the reference.

Parameter names: ``controller``, ``torque_limits_nm``, ``reference_amplitude_rad``,
``reference_omega_rad_s`` and one group per law of :data:`fara_controller.laws.LAWS`,
``<law>.*`` (the fields of the law's gains dataclass). Every gain of every law is declared, so
a law can be swapped in at run time with its own gains.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from fara_common import JOINT_NAMES
from fara_common.joints import check_joint_names
from fara_common.limits import FREQUENCY_MAX_RAD_S, POSITION_MAX_RAD, TORQUE_MAX_NM
from fara_common.model.robot import DEFAULT_TORQUE_LIMITS_NM, RobotModel
from fara_common.parameters import (
    ParamSpec,
    build,
    check_fields,
    param,
    reject_unknown,
    specs,
)
from fara_common.stamps import StampConfig
from fara_common.trajectory import CosineReference
from fara_controller.laws import LAWS, Law, TrackingController

PAIRINGS = ('auto', 'exact', 'newest')
"""Values of the ``pairing`` parameter (see :mod:`fara_controller.core`)."""

GAIN_GROUPS: dict[str, type] = {name: spec.gains for name, spec in LAWS.items()}
"""Each law's gains dataclass, by law name (the parameter group)."""


@dataclass(frozen=True)
class ControllerConfig:
    """Law selection, torque saturation and the reference of eq 28."""

    controller: str = param(
        'proposed', 'control law in use; may be changed at run time', choices=tuple(LAWS)
    )
    torque_limits_nm: list[float] = param(
        DEFAULT_TORQUE_LIMITS_NM, 'saturation of the torque command per joint',
        unit='N m', gt=0.0, high=TORQUE_MAX_NM,
    )
    use_observer: bool = param(
        True, "add the observer's psi_hat (tau_ob of eq 17) for laws that use it; false only "
        'for ablation studies',
    )
    reference_amplitude_rad: list[float] = param(
        [0.5, 0.3, 0.2], 'reference of eq 28: A in q_d = A (cos(w t) - 1)', unit='rad',
        low=-POSITION_MAX_RAD, high=POSITION_MAX_RAD,
    )
    reference_omega_rad_s: list[float] = param(
        [0.5, 1.0, 1.0], 'reference of eq 28: w in q_d = A (cos(w t) - 1)', unit='rad/s',
        low=0.0, high=FREQUENCY_MAX_RAD_S,
    )
    active: bool = param(
        True, 'publish commands; false: standby (steps on every state, so a switch is '
        'bumpless, publishes nothing). At most one controller on a command topic stays '
        'active: one that sees a newer active one goes standby (in realtime once the new one '
        'has published)',
    )
    joints: list[str] = param(
        list(JOINT_NAMES), 'joint names, in model order (joint i of the model is joints[i]); '
        'joint_states may list them in any order, with extra joints; commands are sent in '
        'this order', read_only=True,
    )
    pairing: str = param(
        'auto', 'which estimate a state is controlled with: exact = only the estimate of the '
        'same stamp (lockstep, bit-exact with the offline loop); newest = act on every state '
        'at once with the newest estimate not newer than it (realtime); auto = exact with '
        'use_sim_time, else newest', choices=PAIRINGS, read_only=True,
    )
    max_estimate_age_s: float = param(
        0.01, 'newest pairing: an estimate older than this (or none) is not used, the observer '
        'term is dropped for that step (WARN, counted)', unit='s', low=0.0, high=3600.0,
    )
    def __post_init__(self) -> None:
        check_fields(self)
        check_joint_names(self.joints)

    def reference(self) -> CosineReference:
        """The reference trajectory generator."""
        return CosineReference(self.reference_amplitude_rad, self.reference_omega_rad_s)


def controller_specs() -> list[ParamSpec]:
    """Every parameter of the controller, in declaration order."""
    out = specs(ControllerConfig) + specs(StampConfig)
    for group, cls in GAIN_GROUPS.items():
        out += specs(cls, group + '.')
    return out


@dataclass(frozen=True)
class ControllerSetup:
    """A validated set of controller parameters."""

    config: ControllerConfig
    gains: dict[str, Any]
    stamps: StampConfig = field(default_factory=StampConfig)

    def make_law(self, name: str | None = None) -> Law:
        """The law ``name`` (default: the configured one) with its configured gains."""
        name = name or self.config.controller
        return Law(LAWS[name], self.gains[name])

    def make_controller(self, model: RobotModel, observer_term: bool = False
                        ) -> TrackingController:
        """A tracking controller on ``model`` running the configured law and reference
        (``observer_term``: the observer's estimate added whatever the law, for ablation)."""
        return TrackingController(
            model, self.make_law(), self.config.torque_limits_nm, self.config.use_observer,
            self.config.reference(), observer_term)


def controller_setup(values: Mapping[str, Any]) -> ControllerSetup:
    """Validate flat parameter ``values`` (missing ones take defaults); raises DomainError."""
    reject_unknown(values, controller_specs(), 'controller')
    config = build(ControllerConfig, values)
    gains = {group: build(cls, values, group + '.') for group, cls in GAIN_GROUPS.items()}
    for name, spec in LAWS.items():  # every law is built on a swap: its command must be finite
        Law(spec, gains[name])
    return ControllerSetup(config, gains, build(StampConfig, values))
