"""Parameters declared once: dataclass fields carry their ROS description, unit and range.

A configuration is a frozen dataclass whose fields are made with :func:`param`. From that one
declaration

* :func:`specs` lists the parameters (name, default, description, unit, bounds) that a node
  declares with ROS descriptors, that ``config/*.yaml`` must contain and the README documents;
* :func:`build` makes the dataclass from a flat ``{name: value}`` mapping; the dataclass's own
  ``__post_init__`` enforces the paper's constraints (e.g. ``1/2 < rho1 < 1``) and raises
  :class:`~fara_common.errors.DomainError` with the reason, which the nodes return when they reject
  a parameter set.

No ROS import here: the nodes turn :class:`ParamSpec` into ``ParameterDescriptor``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from fara_common.errors import DomainError

T = TypeVar('T')
ParamValue = bool | int | float | str | list[float] | list[int] | list[str]


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter."""

    name: str
    default: ParamValue
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False

    @property
    def full_description(self) -> str:
        """Description with unit and bounds, as shown by ``ros2 param describe``."""
        text = self.description
        if self.unit:
            text += f' [{self.unit}]'
        if self.choices:
            text += f' (one of: {", ".join(self.choices)})'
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
) -> Any:
    """A dataclass field that is also a declared parameter (see module docstring).

    ``low``/``high`` are inclusive bounds for the ROS descriptor range; strict inequalities of
    the paper are enforced by the dataclass itself.
    """
    meta = {
        'description': description,
        'unit': unit,
        'low': low,
        'high': high,
        'choices': tuple(choices) if choices else None,
        'read_only': read_only,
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
        m = f.metadata
        out.append(
            ParamSpec(
                prefix + f.name,
                default,
                m['description'],
                m['unit'],
                m['low'],
                m['high'],
                m['choices'],
                m['read_only'],
            )
        )
    return out


def check_spec(spec: ParamSpec, value: Any) -> None:
    """Raise :class:`DomainError` if ``value`` breaks the spec's type, range or choices."""
    d = spec.default
    if isinstance(d, bool):
        ok = isinstance(value, bool)
    elif isinstance(d, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(d, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif isinstance(d, str):
        ok = isinstance(value, str)
    else:
        ok = isinstance(value, (list, tuple)) and len(value) == len(d)
    if not ok:
        raise DomainError(f'{spec.name}: expected a value like {d!r}, got {value!r}')
    items = value if isinstance(value, (list, tuple)) else [value]
    for v in items:
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if spec.low is not None and v < spec.low:
                raise DomainError(f'{spec.name} must be >= {spec.low}, got {v}')
            if spec.high is not None and v > spec.high:
                raise DomainError(f'{spec.name} must be <= {spec.high}, got {v}')
    if spec.choices and value not in spec.choices:
        raise DomainError(f'{spec.name} must be one of {", ".join(spec.choices)}, got {value!r}')


def build(cls: type[T], values: Mapping[str, Any], prefix: str = '') -> T:
    """Make ``cls`` from ``{prefix + field: value}`` (missing fields take their defaults).

    Raises :class:`DomainError` naming the parameter and the rule it breaks.
    """
    kwargs = {}
    for spec in specs(cls, prefix):
        if spec.name in values:
            value = values[spec.name]
            check_spec(spec, value)
            if isinstance(spec.default, float):
                value = float(value)
            elif isinstance(spec.default, list):
                value = [float(v) if isinstance(spec.default[0], float) else v for v in value]
            kwargs[spec.name[len(prefix):]] = value
    try:
        return cls(**kwargs)
    except DomainError:
        raise
    except (TypeError, ValueError) as exc:
        raise DomainError(str(exc)) from exc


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
