"""Declared configuration of the observer node: the gains of eq 9 (:class:`ObserverGains`) and
how the node core treats its input (:class:`ObserverCoreConfig`: joints, gaps, stamps, bound)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fara_common import JOINT_NAMES
from fara_common.errors import DomainError
from fara_common.mathutil import require_positive
from fara_common.parameters import ParamSpec, build, param, specs
from fara_observer.observer import ObserverGains


@dataclass(frozen=True)
class ObserverCoreConfig:
    """Input handling of :class:`fara_observer.core.ObserverCore` (see its docstring)."""

    joints: list[str] = param(
        list(JOINT_NAMES), 'joint names, in model order (joint i of the model is joints[i]); '
        'joint_states may list them in any order, with extra joints',
    )
    period_s: float = param(
        0.001, 'nominal sample period: a longer interval is integrated in sub-steps no longer '
        'than this (> 0)', unit='s', low=1e-6, high=1.0,
    )
    max_gap_s: float = param(
        0.25, 'a sample interval longer than this re-initialises the observer (WARN, counted; '
        'beyond ~0.25 s the interpolated state is no better than starting over)',
        unit='s', low=0.0, high=3600.0,
    )
    stamp_reset_s: float = param(
        0.1, 'a stamp this far behind the last one (replayed bag, restarted plant) '
        're-initialises the observer; one less far back is ignored (counted)',
        unit='s', low=0.0, high=3600.0,
    )
    max_estimate_nm: float = param(
        1000.0, 'bound on the magnitude of psi_hat per joint: an estimate beyond it (or '
        'non-finite) is never published, the observer re-initialises (ERROR, counted)',
        unit='N m', low=1.0, high=1e6,
    )

    def __post_init__(self) -> None:
        if len(set(self.joints)) != len(self.joints) or not all(self.joints):
            raise DomainError(f'joints must be distinct non-empty names, got {self.joints}')
        require_positive('period_s', self.period_s)
        if not self.max_gap_s > self.period_s:
            raise DomainError('max_gap_s must be > period_s')
        require_positive('stamp_reset_s', self.stamp_reset_s)
        require_positive('max_estimate_nm', self.max_estimate_nm)


@dataclass(frozen=True)
class ObserverSetup:
    """A validated set of observer parameters."""

    gains: ObserverGains
    core: ObserverCoreConfig


def observer_specs() -> list[ParamSpec]:
    """Every parameter of the observer."""
    return specs(ObserverGains) + specs(ObserverCoreConfig)


def observer_setup(values: Mapping[str, Any]) -> ObserverSetup:
    """Validate flat parameter ``values`` (missing ones take defaults); raises DomainError."""
    unknown = sorted(set(values) - {s.name for s in observer_specs()})
    if unknown:
        raise DomainError(f'unknown observer parameter(s): {", ".join(unknown)}')
    return ObserverSetup(build(ObserverGains, values), build(ObserverCoreConfig, values))


def observer_gains(values: Mapping[str, Any]) -> ObserverGains:
    """The gains of a validated parameter set (see :func:`observer_setup`)."""
    return observer_setup(values).gains
