"""Declared parameters (:class:`fara_common.parameters.ParamSpec`) as rclpy parameters.

:class:`ParameterBinding` declares every spec on a node with a ``ParameterDescriptor``
(description with unit, range from the spec's bounds, read-only flag), validates every
candidate parameter set as a whole with the package's validator (e.g.
``fara_controller.config.controller_setup``) and hands the validated configuration to the node
once the set has been accepted::

    binding = ParameterBinding(node, controller_specs(), controller_setup, on_change)
    setup = binding.config            # validated at start-up (DomainError if not)

A rejected set returns ``SetParametersResult(successful=False, reason=<the DomainError text>)``,
so the parameter keeps its old value and ``ros2 param set`` prints the reason.

Several parameters that must change together (e.g. NFTSMC's ``q`` and ``p``) have to be
set atomically (``set_parameters_atomically``, the ``SetParametersAtomically`` service): rclpy's
``set_parameters`` (the ``SetParameters`` service, ``ros2 param set``) hands the callback one
parameter at a time, so each is validated against the others' current values.
"""

from __future__ import annotations

import array
from collections.abc import Callable, Collection, Mapping, Sequence
import math
import sys
from typing import Any, Generic, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec, check_spec

T = TypeVar('T')

FLOAT_BOUND = sys.float_info.max
"""Bound used for the missing side of a one-sided double range (rclpy needs both); infinity
for a parameter declared ``finite=False``."""
INT_BOUND = 2**63 - 1
"""Bound used for the missing side of a one-sided integer range."""


def descriptor(spec: ParamSpec, read_only: bool = False) -> ParameterDescriptor:
    """The ROS descriptor of ``spec``: description with unit, range, constraints, read-only.

    Everything comes from the spec: ``additional_constraints`` is its rule text (e.g. ``3
    values, each in (0, 10000]``); scalar doubles and integers also get a range (rclpy checks
    ranges only there; its ranges are inclusive, so an exclusive bound is the next
    representable value inside it). The project's validation (``check_spec``) is what decides:
    rclpy's range also accepts values within a relative 1e-6 of an edge.
    """
    d = ParameterDescriptor(
        description=spec.full_description,
        read_only=bool(read_only or spec.read_only),
        additional_constraints=spec.rule_text(),
    )
    if spec.is_list or spec.low is None and spec.high is None:
        return d
    if spec.kind == 'float':
        side = math.inf if not spec.finite else FLOAT_BOUND
        low = -side if spec.low is None else float(spec.low)
        high = side if spec.high is None else float(spec.high)
        d.floating_point_range = [FloatingPointRange(
            from_value=math.nextafter(low, math.inf) if spec.low_open else low,
            to_value=math.nextafter(high, -math.inf) if spec.high_open else high,
            step=0.0,
        )]
    elif spec.kind == 'int':
        ilow = -INT_BOUND if spec.low is None else math.floor(spec.low) + 1 if spec.low_open \
            else math.ceil(spec.low)
        ihigh = INT_BOUND if spec.high is None else math.ceil(spec.high) - 1 if spec.high_open \
            else math.floor(spec.high)
        d.integer_range = [IntegerRange(from_value=ilow, to_value=ihigh, step=0)]
    return d


def _declare(node: Node, spec: ParamSpec, desc: ParameterDescriptor) -> None:
    """Declare ``spec`` on ``node``; an override outside the range raises the declaration's
    :class:`~fara_common.parameters.ParamError` (``proposed.kappa1 must be > 0 and <= 10000,
    got 1e+308``) rather than rclpy's text about the descriptor's edges (5e-324 for an
    exclusive 0)."""
    try:
        node.declare_parameter(spec.name, spec.default, desc)
    except InvalidParameterValueException:
        loose = ParameterDescriptor(description=desc.description, read_only=desc.read_only,
                                    additional_constraints=desc.additional_constraints)
        node.declare_parameter(spec.name, spec.default, loose)  # to read the override
        check_spec(spec, to_python(node.get_parameter(spec.name).value))
        raise  # a value rclpy's range refuses and the declaration accepts: rclpy's error


def to_python(value: Any) -> Any:
    """A ROS parameter value as the plain Python value the validators expect (arrays -> list)."""
    if isinstance(value, (array.array, tuple)):
        return list(value)
    if isinstance(value, list):
        return list(value)
    return value


def to_overrides(values: Mapping[str, Any]) -> list[Parameter]:
    """``{name: value}`` as rclpy ``Parameter`` overrides (for tests)."""
    return [Parameter(name, value=to_python(v)) for name, v in values.items()]


class ParameterBinding(Generic[T]):
    """Declares ``specs`` on ``node`` and keeps ``config = validate(values)`` in sync.

    Args:
        node: the node that owns the parameters.
        specs: the declared parameters; each is declared with its default, so a node without a
            parameters file runs with the specs' defaults.
        validate: builds the configuration from the complete ``{name: value}`` mapping; raises
            :class:`DomainError` with the reason if the set is invalid.
        on_change: called with the new configuration after an accepted set (not at start-up).
        read_only: names declared read-only in addition to the specs' own flags.

    Raises:
        DomainError: if the initial values (defaults and overrides) are invalid.
    """

    def __init__(
        self,
        node: Node,
        specs: Sequence[ParamSpec],
        validate: Callable[[Mapping[str, Any]], T],
        on_change: Callable[[T], None] | None = None,
        read_only: Collection[str] = (),
    ) -> None:
        self._validate = validate
        self._on_change = on_change
        self._names = frozenset(s.name for s in specs)
        for spec in specs:
            _declare(node, spec, descriptor(spec, spec.name in read_only))
        self.values: dict[str, Any] = {
            s.name: to_python(node.get_parameter(s.name).value) for s in specs
        }
        self.config: T = validate(self.values)
        self._candidate: tuple[dict[str, Any], T] | None = None
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _proposed(self, params: Sequence[Parameter]) -> dict[str, Any] | None:
        mine = {p.name: to_python(p.value) for p in params if p.name in self._names}
        if not mine:
            return None
        return {**self.values, **mine}

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        candidate = self._proposed(params)
        if candidate is None:
            return SetParametersResult(successful=True)
        try:
            config = self._validate(candidate)
        except (DomainError, ValueError, TypeError, ArithmeticError) as exc:
            # DomainError is the validators' answer; anything else is a validator that missed a
            # case, still a rejected set rather than an exception in the parameter service
            return SetParametersResult(successful=False, reason=str(exc))
        self._candidate = (candidate, config)
        return SetParametersResult(successful=True)

    def _post_set(self, params: list[Parameter]) -> None:
        candidate = self._proposed(params)
        if candidate is None:
            return
        cached = self._candidate
        self._candidate = None
        if cached is not None and cached[0] == candidate:
            config = cached[1]
        else:  # pragma: no cover - another callback's set in between; validate again
            config = self._validate(candidate)
        self.values = candidate
        self.config = config
        if self._on_change is not None:
            self._on_change(config)
