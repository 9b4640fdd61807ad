"""Declared configuration of the observer node: the gains of eq 9 (:class:`ObserverGains`) and
how the node core treats its input (:class:`ObserverCoreConfig`: joints, gaps, stamps, bound)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Any

from fara_common import JOINT_NAMES
from fara_common.errors import DomainError
from fara_common.joints import check_joint_names
from fara_common.model.robot import RobotModel
from fara_common.parameters import (
    ParamSpec,
    build,
    check_fields,
    derived,
    param,
    reject_unknown,
    specs,
)
from fara_common.stamps import StampConfig
from fara_observer.observer import ObserverGains, Usosmdo


@dataclass(frozen=True)
class ObserverCoreConfig:
    """Input handling of :class:`fara_observer.core.ObserverCore` (see its docstring)."""

    joints: list[str] = param(
        list(JOINT_NAMES), 'joint names, in model order (joint i of the model is joints[i]); '
        'joint_states may list them in any order, with extra joints', read_only=True,
    )
    period_s: float = param(
        0.001, 'nominal sample period: a longer interval is integrated in sub-steps no longer '
        'than this (>= 0.1 ms: each sub-step costs a full observer update)', unit='s', low=1e-4,
        high=1.0,
    )
    max_gap_s: float = param(
        0.25, 'a sample interval longer than this re-initialises the observer (WARN, counted; '
        'beyond ~0.25 s the interpolated state is no better than starting over)',
        unit='s', low=0.0, high=10.0,
    )
    max_substeps: int = param(
        1000, 'most sub-steps per sample: an interval needing more re-initialises the observer '
        '(WARN, counted), so one sample never costs more than this many observer updates',
        low=1, high=10000,
    )
    max_estimate_nm: float = param(
        1000.0, 'bound on the magnitude of psi_hat per joint: an estimate beyond it (or '
        'non-finite) is never published, the observer re-initialises (ERROR, counted)',
        unit='N m', low=1.0, high=1e6,
    )

    def __post_init__(self) -> None:
        check_fields(self)
        check_joint_names(self.joints)
        if not self.max_gap_s > self.period_s:
            raise DomainError('max_gap_s must be > period_s')


@dataclass(frozen=True)
class ObserverSetup:
    """A validated set of observer parameters."""

    gains: ObserverGains
    core: ObserverCoreConfig
    stamps: StampConfig = field(default_factory=StampConfig)


def observer_specs() -> list[ParamSpec]:
    """Every parameter of the observer."""
    return specs(ObserverGains) + specs(ObserverCoreConfig) + specs(StampConfig)


@cache
def _nominal() -> RobotModel:
    return RobotModel()


def observer_setup(values: Mapping[str, Any]) -> ObserverSetup:
    """Validate flat parameter ``values`` (missing ones take defaults; the observer is built
    once with the gains, so the constants it caches, e.g. ``1.5 gamma^2``, are checked
    finite); raises DomainError."""
    reject_unknown(values, observer_specs(), 'observer')
    gains = build(ObserverGains, values)
    derived('observer', lambda: Usosmdo(_nominal(), gains))
    return ObserverSetup(gains, build(ObserverCoreConfig, values), build(StampConfig, values))


def observer_gains(values: Mapping[str, Any]) -> ObserverGains:
    """The gains of a validated parameter set (see :func:`observer_setup`)."""
    return observer_setup(values).gains
