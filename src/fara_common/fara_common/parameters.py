"""Parameters declared once: dataclass fields carry their description, unit and bounds.

A configuration is a frozen dataclass whose fields are made with :func:`param`. Everything
else is derived from that one declaration:

* :func:`specs` lists the parameters (:class:`ParamSpec`: name, default, description, unit,
  bounds, list length, choices); ``fara_common.ros.ros_params`` turns a spec into the ROS
  ``ParameterDescriptor`` (range, constraints text, read-only), ``fara_bringup.param_docs``
  into ``config/*.yaml`` and docs/parameters.md;
* :func:`check_spec` is the one validation of a value against its spec (type, finiteness,
  bounds, list length, choices). Every declared dataclass calls :func:`check_fields` first in
  its ``__post_init__``, which then holds only the rules that involve several fields (e.g.
  odd ``q, p`` with ``1 < q/p < 2``);
* :func:`build` makes the dataclass from a flat ``{name: value}`` mapping, :func:`reject_unknown`
  is the unknown-name guard of a node's whole set and :func:`derived` builds the runtime object a
  set configures and requires every constant it caches to be finite (powers of gains overflow).

Bounds: ``low``/``high`` are inclusive, ``gt``/``lt`` exclusive. Numbers must be finite unless
declared ``finite=False`` (NaN is never accepted). A list has the default's length unless
declared with ``length=(min, max)``; its bounds and kind apply to each element. Every numeric
parameter of the suite declares both bounds (a test checks), so its maximum is documented in
``ros2 param describe``, the YAML comments and docs/parameters.md.

Errors are :class:`ParamError` (a :class:`~fara_common.errors.DomainError`) whose text names the
parameter and the rule, e.g. ``proposed.kappa1 must be > 0 and <= 10000, got 1e+308``.

No ROS import here.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
import dataclasses
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from fara_common.errors import DomainError

T = TypeVar('T')
ParamValue = bool | int | float | str | list[float] | list[int] | list[str]

ROS_BUILTIN = frozenset({'use_sim_time', 'start_type_description_service'})
"""Parameters rclpy declares on every node; a parameters file may set them."""

_KIND_TEXT = {'bool': 'true or false', 'int': 'an integer', 'float': 'a number',
              'str': 'a string'}


class ParamError(DomainError):
    """A value breaks the rule of a declared parameter; ``str()`` names both."""

    def __init__(self, name: str, rule: str, value: Any) -> None:
        self.name, self.rule, self.value = name, rule, value
        super().__init__(f'{name} must be {rule}, got {_value_text(value)}')

    def renamed(self, name: str) -> ParamError:
        """The same error for parameter ``name`` (a field under a group prefix)."""
        return ParamError(name, self.rule, self.value)


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'int'
    if isinstance(value, float):
        return 'float'
    if isinstance(value, str):
        return 'str'
    raise TypeError(f'cannot declare a parameter with default {value!r}')


def _num(x: float) -> str:
    """A bound as text: integers without a fraction, others as ``repr``."""
    if isinstance(x, int) or (math.isfinite(x) and x.is_integer() and abs(x) < 1e16):
        return str(int(x))
    return repr(float(x))


def _value_text(value: Any) -> str:
    if isinstance(value, float):
        return _num(value) if value.is_integer() and abs(value) < 1e16 else repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_value_text(v) for v in value) + ']'
    return repr(value)


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter (see module docstring)."""

    name: str
    default: ParamValue
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    low_open: bool = False
    """``low`` is exclusive (``value > low``)."""
    high_open: bool = False
    """``high`` is exclusive (``value < high``)."""
    length: tuple[int, int] | None = None
    """Lists only: the allowed number of values, ``(min, max)`` inclusive."""
    finite: bool = True
    """Numbers only: infinities rejected (NaN always is)."""

    @property
    def is_list(self) -> bool:
        """True for list parameters."""
        return isinstance(self.default, list)

    @property
    def kind(self) -> str:
        """``bool``, ``int``, ``float`` or ``str``: the type of the value, or of each element."""
        return _kind(self.default[0] if isinstance(self.default, list) else self.default)

    @property
    def is_number(self) -> bool:
        """True for int and float parameters (scalars or lists)."""
        return self.kind in ('int', 'float')

    def bounds_text(self) -> str:
        """The bounds as ``> 0 and <= 10000`` (empty if unbounded)."""
        parts = []
        if self.low is not None:
            parts.append(f'{">" if self.low_open else ">="} {_num(self.low)}')
        if self.high is not None:
            parts.append(f'{"<" if self.high_open else "<="} {_num(self.high)}')
        return ' and '.join(parts)

    def interval_text(self) -> str:
        """The bounds as an interval, ``(0, 10000]`` (empty if unbounded)."""
        if self.low is None and self.high is None:
            return ''
        low = '-inf' if self.low is None else _num(self.low)
        high = 'inf' if self.high is None else _num(self.high)
        return (f'{"(" if self.low_open or self.low is None else "["}{low}, '
                f'{high}{")" if self.high_open or self.high is None else "]"}')

    def length_text(self) -> str:
        """``3 values`` or ``1 to 64 values`` (empty for scalars)."""
        if self.length is None:
            return ''
        lo, hi = self.length
        return f'{lo} values' if lo == hi else f'{lo} to {hi} values'

    def rule_text(self) -> str:
        """Every rule of the spec in one phrase, e.g. ``3 values, each in (0, 10000]``."""
        parts = [self.length_text()] if self.is_list else []
        interval = self.interval_text()
        if interval:
            parts.append(('each in ' if self.is_list else 'in ') + interval)
        if self.choices:
            parts.append('one of: ' + ', '.join(self.choices))
        return ', '.join(p for p in parts if p)

    @property
    def full_description(self) -> str:
        """Description with unit and rules, as shown by ``ros2 param describe``."""
        text = self.description
        if self.unit:
            text += f' [{self.unit}]'
        rule = self.rule_text()
        if rule:
            text += f' ({rule})'
        return text


def param(
    default: Any,
    description: str,
    *,
    unit: str = '',
    low: float | None = None,
    high: float | None = None,
    choices: Sequence[str] | None = None,
    read_only: bool = False,
    gt: float | None = None,
    lt: float | None = None,
    length: int | tuple[int, int] | None = None,
    finite: bool = True,
) -> Any:
    """A dataclass field that is also a declared parameter (see module docstring).

    Args:
        default: the default value; its type is the parameter's (a list: of its elements).
        description: what the parameter is, for ``ros2 param describe``, YAML and the docs.
        unit: the unit of the value (of each element).
        low, high: inclusive bounds; gt, lt: exclusive bounds (give ``low`` or ``gt``, not
            both; ``high`` or ``lt``, not both).
        choices: the allowed strings.
        read_only: fixed for the life of the node.
        length: lists only: the allowed number of values, fixed (an int) or ``(min, max)``;
            default: the default's length.
        finite: numbers only: False also accepts +-inf.
    """
    if low is not None and gt is not None or high is not None and lt is not None:
        raise TypeError('give low or gt (high or lt), not both')
    if isinstance(default, (list, tuple)):
        if not default:
            raise TypeError('a list parameter needs a non-empty default (it fixes the type)')
        n = len(default) if length is None else length
        size = (n, n) if isinstance(n, int) else (int(n[0]), int(n[1]))
    elif length is not None:
        raise TypeError('length applies to list parameters only')
    else:
        size = None
    meta = {
        'description': description,
        'unit': unit,
        'low': low if gt is None else gt,
        'high': high if lt is None else lt,
        'choices': tuple(choices) if choices else None,
        'read_only': read_only,
        'low_open': gt is not None,
        'high_open': lt is not None,
        'length': size,
        'finite': finite,
    }
    if isinstance(default, (list, tuple)):
        value = list(default)
        return dataclasses.field(default_factory=lambda: list(value), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def specs(cls: type, prefix: str = '') -> list[ParamSpec]:
    """The parameters declared by dataclass ``cls``, names prefixed with ``prefix``."""
    out = []
    for f in dataclasses.fields(cls):
        if 'description' not in f.metadata:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        else:
            default = f.default_factory()  # type: ignore[misc]
        out.append(ParamSpec(prefix + f.name, default, **f.metadata))
    return out


def _type_ok(kind: str, value: Any) -> bool:
    if kind == 'bool':
        return isinstance(value, (bool, np.bool_))
    if isinstance(value, (bool, np.bool_)):
        return False
    if kind == 'int':
        return isinstance(value, (int, np.integer))
    if kind == 'float':
        return isinstance(value, (int, float, np.integer, np.floating))
    return isinstance(value, str)


def check_spec(spec: ParamSpec, value: Any) -> None:
    """Raise :class:`ParamError` if ``value`` breaks the spec's type, length, finiteness,
    bounds or choices (the one validation of a single parameter)."""
    kind = spec.kind
    if spec.is_list:
        lo, hi = spec.length or (0, 0)
        if not isinstance(value, (list, tuple)) or not lo <= len(value) <= hi:
            raise ParamError(spec.name, f'a list of {spec.length_text()}', value)
        items = list(value)
    else:
        items = [value]
    if not all(_type_ok(kind, v) for v in items):
        each = f'a list of {spec.length_text()}, each ' if spec.is_list else ''
        raise ParamError(spec.name, each + _KIND_TEXT[kind], value)
    each = ' (each value)' if spec.is_list else ''
    if kind in ('int', 'float'):
        for v in items:
            if not _type_ok('int', v) and (math.isnan(v) or spec.finite and math.isinf(v)):
                raise ParamError(spec.name, 'finite' + each, value)
            low_bad = spec.low is not None and (v <= spec.low if spec.low_open else v < spec.low)
            high_bad = spec.high is not None and (
                v >= spec.high if spec.high_open else v > spec.high)
            if low_bad or high_bad:
                raise ParamError(spec.name, spec.bounds_text() + each, value)
    if spec.choices:
        for v in items:
            if v not in spec.choices:
                raise ParamError(spec.name, 'one of ' + ', '.join(spec.choices) + each, value)


def check_fields(obj: Any) -> None:
    """:func:`check_spec` on every declared field of dataclass instance ``obj`` (call it first
    in ``__post_init__``)."""
    for spec in specs(type(obj)):
        check_spec(spec, getattr(obj, spec.name))


def _coerce(spec: ParamSpec, value: Any) -> Any:
    """Integers given for a float parameter (or its elements) as floats; tuples as lists.
    Anything else is passed on unchanged for :func:`check_spec` to judge."""
    def one(v: Any) -> Any:
        if spec.kind == 'float' and _type_ok('int', v):
            try:
                return float(v)
            except OverflowError:
                raise ParamError(spec.name, 'finite', value) from None
        return v

    if isinstance(value, (list, tuple)):
        return [one(v) for v in value]
    return one(value)


def build(cls: type[T], values: Mapping[str, Any], prefix: str = '') -> T:
    """Make ``cls`` from ``{prefix + field: value}`` (missing fields take their defaults;
    names of other groups are ignored, see :func:`reject_unknown`).

    Raises :class:`DomainError` naming the parameter (with ``prefix``) and the rule it breaks.
    """
    kwargs = {}
    for spec in specs(cls, prefix):
        if spec.name in values:
            kwargs[spec.name[len(prefix):]] = _coerce(spec, values[spec.name])
    try:
        return cls(**kwargs)
    except ParamError as exc:
        raise exc.renamed(prefix + exc.name) from None
    except DomainError as exc:
        if prefix:
            raise DomainError(f'{prefix.rstrip(".")}: {exc}') from None
        raise
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise DomainError(f'{prefix.rstrip(".") or cls.__name__}: {exc}') from exc


def reject_unknown(values: Iterable[str], declared: Iterable[ParamSpec], owner: str) -> None:
    """Raise :class:`DomainError` if ``values`` names a parameter ``declared`` lacks (rclpy's
    own :data:`ROS_BUILTIN` parameters are allowed)."""
    known = {s.name for s in declared} | ROS_BUILTIN
    unknown = sorted(set(values) - known)
    if unknown:
        raise DomainError(f'unknown {owner} parameter(s): {", ".join(unknown)}')


def derived(owner: str, make: Callable[[], T], skip: Collection[str] = ()) -> T:
    """``make()`` (the runtime object a configuration sets up, e.g. a control law caching
    powers of its gains), with every float and array it caches required finite.

    Raises :class:`DomainError` naming ``owner`` if a constant overflows (Python raises
    ``OverflowError`` on ``1e308 ** 1.6``; ``1 / 1e-323`` is ``inf``).
    """
    try:
        obj = make()
    except ArithmeticError as exc:
        raise DomainError(f'{owner}: a derived constant overflows ({exc})') from None
    bad = []
    for key, value in vars(obj).items():
        if key in skip:
            continue
        if isinstance(value, float) and not math.isfinite(value) or (
            isinstance(value, np.ndarray) and value.dtype.kind == 'f'
            and not np.isfinite(value).all()
        ):
            bad.append(f'{key.lstrip("_")} = {value}')
    if bad:
        raise DomainError(f'{owner}: derived constants must be finite, got {", ".join(bad)}')
    return obj


def load_ros_params(path: str | Path, node_name: str | None = None) -> dict[str, Any]:
    """Read a ROS 2 parameters YAML file (``/**`` or ``<node>`` section of ``ros__parameters``)
    into a flat ``{dotted.name: value}`` dict."""
    import yaml

    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text(encoding='utf-8')) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise DomainError(f'cannot read parameters file {p}: {exc}') from exc
    flat: dict[str, Any] = {}
    keys = ['/**', '**'] + ([node_name, '/' + node_name] if node_name else [])
    for key in keys:
        section = doc.get(key, {}) if isinstance(doc, dict) else {}
        _flatten(section.get('ros__parameters', {}) if isinstance(section, dict) else {}, '', flat)
    return flat


def _flatten(tree: Mapping[str, Any], prefix: str, out: dict[str, Any]) -> None:
    for k, v in tree.items():
        if isinstance(v, Mapping):
            _flatten(v, f'{prefix}{k}.', out)
        else:
            out[prefix + k] = v
