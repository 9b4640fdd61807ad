"""The parameter system: one declaration gives the validation and the ROS descriptor."""

from __future__ import annotations

from dataclasses import dataclass
import math

import pytest

from fara_common.errors import DomainError
from fara_common.parameters import (
    ParamSpec,
    build,
    check_fields,
    check_spec,
    derived,
    param,
    reject_unknown,
    specs,
)
from fara_common.ros.ros_params import descriptor


@dataclass(frozen=True)
class Example:
    gain: float = param(1.0, 'a gain', unit='1/s', gt=0.0, high=10.0)
    exponent: float = param(0.6, 'an exponent', gt=0.5, lt=1.0)
    count: int = param(3, 'a count', low=1, lt=9)
    vector: list[float] = param([1.0, 2.0], 'a vector', low=-1.0, high=5.0)
    names: list[str] = param(['a'], 'names', length=(1, 3))
    mode: str = param('x', 'a mode', choices=('x', 'y'))
    unbounded: float = param(0.0, 'may be infinite', low=0.0, finite=False)

    def __post_init__(self) -> None:
        check_fields(self)


SPEC = {s.name: s for s in specs(Example, 'ex.')}


@pytest.mark.parametrize(('name', 'value', 'rule'), [
    ('ex.gain', 0.0, 'ex.gain must be > 0 and <= 10, got 0'),
    ('ex.gain', 10.000001, 'ex.gain must be > 0 and <= 10, got 10.000001'),
    ('ex.gain', math.nan, 'ex.gain must be finite, got nan'),
    ('ex.gain', math.inf, 'ex.gain must be finite, got inf'),
    ('ex.gain', '1', "ex.gain must be a number, got '1'"),
    ('ex.gain', True, 'ex.gain must be a number, got True'),
    ('ex.exponent', 0.5, 'ex.exponent must be > 0.5 and < 1, got 0.5'),
    ('ex.exponent', 1.0, 'ex.exponent must be > 0.5 and < 1, got 1'),
    ('ex.count', 9, 'ex.count must be >= 1 and < 9, got 9'),
    ('ex.count', 2.0, 'ex.count must be an integer, got 2'),
    ('ex.vector', [1.0], 'ex.vector must be a list of 2 values, got [1]'),
    ('ex.vector', [1.0, 6.0], 'ex.vector must be >= -1 and <= 5 (each value), got [1, 6]'),
    ('ex.vector', [1.0, math.nan], 'ex.vector must be finite (each value), got [1, nan]'),
    ('ex.names', [], 'ex.names must be a list of 1 to 3 values, got []'),
    ('ex.names', ['a'] * 4, 'ex.names must be a list of 1 to 3 values'),
    ('ex.names', ['a', 2], 'ex.names must be a list of 1 to 3 values, each a string'),
    ('ex.mode', 'z', "ex.mode must be one of x, y, got 'z'"),
    ('ex.unbounded', math.nan, 'ex.unbounded must be finite, got nan'),
    ('ex.unbounded', -math.inf, 'ex.unbounded must be >= 0, got -inf'),
])
def test_a_value_breaking_its_declaration_is_rejected_with_name_and_rule(
    name: str, value: object, rule: str
) -> None:
    with pytest.raises(DomainError) as exc:
        check_spec(SPEC[name], value)
    assert str(exc.value).startswith(rule)
    with pytest.raises(DomainError) as exc:  # the same text through the dataclass
        build(Example, {name: value}, 'ex.')
    assert str(exc.value).startswith(rule)


@pytest.mark.parametrize(('name', 'value'), [
    ('ex.gain', 10.0), ('ex.gain', 5e-324), ('ex.exponent', 0.5000001), ('ex.count', 1),
    ('ex.count', 8), ('ex.vector', [-1, 5]), ('ex.names', ['a', 'b', 'c']), ('ex.mode', 'y'),
    ('ex.unbounded', math.inf),
])
def test_a_value_inside_its_declaration_is_accepted(name: str, value: object) -> None:
    check_spec(SPEC[name], value)
    built = build(Example, {name: value}, 'ex.')
    assert getattr(built, name[3:]) == value


def test_integers_given_for_floats_become_floats() -> None:
    built = build(Example, {'ex.gain': 2, 'ex.vector': (1, 2)}, 'ex.')
    assert type(built.gain) is float and built.vector == [1.0, 2.0]
    assert all(type(v) is float for v in built.vector)


def test_direct_construction_is_checked_too() -> None:
    with pytest.raises(DomainError, match='gain must be > 0 and <= 10, got 1e'):
        Example(gain=1e308)


def test_unknown_names_are_rejected_once_for_the_whole_set() -> None:
    reject_unknown({'ex.gain': 1.0, 'use_sim_time': True}, SPEC.values(), 'example')
    with pytest.raises(DomainError, match=r'unknown example parameter\(s\): ex.gian, zeta'):
        reject_unknown({'ex.gian': 1.0, 'zeta': 2}, SPEC.values(), 'example')


def test_derived_constants_must_be_finite() -> None:
    class Law:
        def __init__(self, k: float) -> None:
            self._k_pow = k ** 1.6
            self._inv = 1.0 / (k * 1.7)

    assert derived('law', lambda: Law(3.0))._k_pow == 3.0 ** 1.6
    with pytest.raises(DomainError, match='law: a derived constant overflows'):
        derived('law', lambda: Law(1e308))  # Python raises OverflowError here
    with pytest.raises(DomainError, match='law: derived constants must be finite, got inv = inf'):
        derived('law', lambda: Law(5e-324))  # and silently gives inf here


def test_declaration_errors() -> None:
    with pytest.raises(TypeError):
        param(1.0, 'x', low=0.0, gt=0.0)
    with pytest.raises(TypeError):
        param([], 'x')
    with pytest.raises(TypeError):
        param(1.0, 'x', length=3)


def test_rule_text_states_every_rule() -> None:
    assert SPEC['ex.gain'].full_description == 'a gain [1/s] (in (0, 10])'
    assert SPEC['ex.vector'].rule_text() == '2 values, each in [-1, 5]'
    assert SPEC['ex.names'].rule_text() == '1 to 3 values'
    assert SPEC['ex.mode'].rule_text() == 'one of: x, y'
    assert SPEC['ex.unbounded'].rule_text() == 'in [0, inf)'


def _accepted(spec: ParamSpec, value: object) -> bool:
    try:
        check_spec(spec, value)
    except DomainError:
        return False
    return True


def descriptor_edges(spec: ParamSpec) -> tuple[float, float] | None:
    d = descriptor(spec)
    if d.floating_point_range:
        r = d.floating_point_range[0]
        return r.from_value, r.to_value
    if d.integer_range:
        r = d.integer_range[0]
        return r.from_value, r.to_value
    return None


def test_the_ros_range_is_the_declared_one_exactly() -> None:
    """rclpy's ranges are inclusive: an exclusive bound becomes the next value inside."""
    scalars = [s for s in SPEC.values() if not s.is_list and s.is_number]
    assert len(scalars) == 4
    for spec in SPEC.values():
        edges = descriptor_edges(spec)
        assert descriptor(spec).additional_constraints == spec.rule_text()
        if spec not in scalars:
            assert edges is None, spec.name  # rclpy checks no range on arrays
            continue
        assert edges is not None, spec.name
        low, high = edges
        assert _accepted(spec, low) and _accepted(spec, high), spec.name
        if spec.kind == 'float':
            below, above = math.nextafter(low, -math.inf), math.nextafter(high, math.inf)
        else:
            below, above = low - 1, high + 1
        assert not _accepted(spec, below), spec.name
        assert not _accepted(spec, above) or above == math.inf == high, spec.name
