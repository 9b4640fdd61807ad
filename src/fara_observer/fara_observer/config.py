"""Declared configuration of the observer node (gains of eq 9 and its initial estimate)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec, build, specs
from fara_observer.observer import ObserverGains


def observer_specs() -> list[ParamSpec]:
    """Every parameter of the observer."""
    return specs(ObserverGains)


def observer_gains(values: Mapping[str, Any]) -> ObserverGains:
    """Validate flat parameter ``values``; raises DomainError with the reason."""
    unknown = sorted(set(values) - {s.name for s in observer_specs()})
    if unknown:
        raise DomainError(f'unknown observer parameter(s): {", ".join(unknown)}')
    return build(ObserverGains, values)
