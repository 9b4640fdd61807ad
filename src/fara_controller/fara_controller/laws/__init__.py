"""The control laws: every module that declares ``LAW = LawSpec(...)`` (no ROS import).

A law is one module (docs/laws.md walks through writing one): the modules of this package, and
those another installed package registers under the entry-point group :data:`GROUP`
(``fara.laws``), one line per law in its ``setup.py``::

    entry_points={'fara.laws': ['stsmc = my_laws.stsmc:LAW']}

:data:`LAWS` holds them all, by name, in their declared order (the built-in laws first). Every
list of laws in the suite (the ``controller`` parameter's choices, the per-law nodes, the
command line, the configuration files and their docs, the figures, the studies) is made from
it. A law that cannot be loaded (an import error, a declaration that is not a ``LawSpec``, a
name already taken or reserved) is reported on stderr in one line naming its package, and the
other laws work as before.
"""

from __future__ import annotations

from importlib import import_module, metadata
import pkgutil
import sys

from fara_common.contract import CONTROLLER_NODE, SUITE_NODES, law_node_name
from fara_controller.laws.law_kernel import Deviation, Law, LawOutput, LawSpec
from fara_controller.laws.tracking import ControlStep, StepCounters, TrackingController

GROUP = 'fara.laws'
"""The entry-point group of the laws of other packages."""
_NOT_LAWS = frozenset({'law_kernel', 'torque', 'tracking'})
"""Modules of this package that are the laws' machinery, not laws."""

PROBLEMS: list[str] = []
"""One line per law that could not be loaded (each also printed on stderr, once)."""


def _check(spec: object, where: str, laws: dict[str, LawSpec]) -> LawSpec | None:
    if not isinstance(spec, LawSpec):
        PROBLEMS.append(f'{where}: LAW is a {type(spec).__name__}, not a LawSpec')
        return None
    node = law_node_name(spec.name)
    if spec.name in laws or node in SUITE_NODES or node == CONTROLLER_NODE:
        PROBLEMS.append(f'{where}: the law name {spec.name!r} is taken')
        return None
    return spec


def _builtin(laws: dict[str, LawSpec]) -> None:
    for info in pkgutil.iter_modules(__path__):
        if info.name in _NOT_LAWS or info.name.startswith('_'):
            continue
        module = import_module(f'{__name__}.{info.name}')
        spec = getattr(module, 'LAW', None)
        if spec is not None and (ok := _check(spec, f'{__name__}.{info.name}', laws)):
            laws[ok.name] = ok


def _plugins(laws: dict[str, LawSpec]) -> None:
    for ep in metadata.entry_points(group=GROUP):
        package = ep.dist.name if ep.dist is not None else ep.value.split(':')[0]
        where = f'law {ep.name!r} of package {package} ({ep.value})'
        try:
            spec = ep.load()
        except Exception as exc:  # noqa: BLE001 - a broken plug-in is reported, not fatal
            PROBLEMS.append(f'{where}: not loaded: {type(exc).__name__}: {exc}'.splitlines()[0])
            continue
        ok = _check(spec, where, laws)
        if ok is not None and ok.name != ep.name:
            PROBLEMS.append(f'{where}: the entry point says {ep.name!r}, the law {ok.name!r}')
        elif ok is not None:
            laws[ok.name] = ok


def _load() -> dict[str, LawSpec]:
    laws: dict[str, LawSpec] = {}
    _builtin(laws)
    _plugins(laws)
    for line in PROBLEMS:
        print(f'fara: {line}', file=sys.stderr)
    return dict(sorted(laws.items(), key=lambda kv: (
        kv[1].order if kv[1].order is not None else 1_000_000, kv[0])))


LAWS: dict[str, LawSpec] = _load()
"""Every law, by the name used on the command line and in the ``controller`` parameter."""

PAPER_LAWS: tuple[str, ...] = tuple(
    name for name, spec in sorted(LAWS.items(), key=lambda kv: -(kv[1].paper_rmse_rad or (0,))[0])
    if spec.paper_rmse_rad is not None)
"""The laws of the paper's Table 3, in its ordering: the largest RMSE first (SMC, NFTSMC, the
proposed law)."""


def make_law(name: str, gains: object = None) -> Law:
    """The law ``name`` with ``gains`` (an instance of its gains dataclass; default gains if
    None)."""
    return Law(LAWS[name], gains)


def deviations() -> list[tuple[Deviation, str]]:
    """Every law's declared deviations from the printed paper, with the law's module."""
    return [(d, spec.command.__module__) for spec in LAWS.values() for d in spec.deviations]


__all__ = [
    'GROUP',
    'LAWS',
    'PAPER_LAWS',
    'ControlStep',
    'Deviation',
    'Law',
    'LawOutput',
    'LawSpec',
    'StepCounters',
    'TrackingController',
    'deviations',
    'make_law',
]
