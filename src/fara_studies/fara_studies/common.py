"""What every study shares: the study interface, laws, tables and figure helpers."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

from fara_controller.laws import LAWS  # noqa: E402
from fara_controller.laws import PAPER_LAWS as PAPER_ORDER  # noqa: E402
from fara_studies.output import write_atomic  # noqa: E402
from fara_studies.run import RunSpec  # noqa: E402

ALL_LAWS: tuple[str, ...] = tuple(LAWS)
"""Every law (:data:`fara_controller.laws.LAWS`), in its declared order."""
PAPER_LAWS: tuple[str, ...] = tuple(n for n in LAWS if n in PAPER_ORDER)
"""The laws of the paper's Table 3, in the suite's order."""
COLOURS: dict[str, str] = {name: spec.colour for name, spec in LAWS.items()}
LAW_NAMES: dict[str, str] = {name: spec.label for name, spec in LAWS.items()}
"""What a report or figure calls each law (its declared label: the computed-torque PD is "PD";
the law's identifier stays ``ctc`` on the command line and in data)."""

Record = dict[str, Any]


class Study(Protocol):
    """A study: its options, its runs and its report."""

    name: str
    help: str
    default_duration_s: float
    default_laws: tuple[str, ...]

    def add_arguments(self, p: argparse.ArgumentParser) -> None: ...

    def specs(self, args: argparse.Namespace) -> list[RunSpec]: ...

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        """Markdown body of report.md; writes its figures into ``figures``."""
        ...


def int_in(lo: int, hi: int | None = None) -> Callable[[str], int]:
    """argparse type: an integer in ``[lo, hi]`` (``hi = None``: no upper bound)."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected an integer, got {text!r}') from None
        if v < lo or (hi is not None and v > hi):
            bound = f'>= {lo}' if hi is None else f'in {lo}..{hi}'
            raise argparse.ArgumentTypeError(f'expected an integer {bound}, got {text!r}')
        return v
    return parse


def succeeded(records: Sequence[Record]) -> list[Record]:
    """The records of the runs that did not raise (``error`` None)."""
    return [r for r in records if r.get('error') is None]


def worst(values: Sequence[float | None] | None) -> float | None:
    """Largest value over the joints; None if any joint has none."""
    if values is None or any(v is None for v in values):
        return None
    return max(values)  # type: ignore[type-var]


def fmt(v: float | None, spec: str = '.3g') -> str:
    return '-' if v is None else format(v, spec)


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A markdown table (cells already formatted)."""
    lines = ['| ' + ' | '.join(headers) + ' |', '|' + '---|' * len(headers)]
    lines += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def joints(values: Sequence[float | None] | None, spec: str = '.3g') -> str:
    """Three per-joint values as ``a, b, c``."""
    if values is None:
        return '-'
    return ', '.join(fmt(v, spec) for v in values)


def save(fig: Any, figures: Path, name: str, tight: bool = True) -> str:
    """Save ``fig`` as figures/NAME.png (``tight``: after ``tight_layout``); returns the
    markdown image line."""
    figures.mkdir(parents=True, exist_ok=True)
    if tight:
        fig.tight_layout()
    try:
        write_atomic(figures / f'{name}.png', lambda tmp: fig.savefig(tmp, dpi=110, format='png'))
    finally:
        plt.close(fig)
    return f'![{name}](figures/{name}.png)'


def new_figure(ncols: int = 1, width: float = 6.4, height: float = 4.2) -> tuple[Any, Any]:
    return plt.subplots(1, ncols, figsize=(width * ncols, height), squeeze=False)


def by_law(records: Sequence[Record]) -> dict[str, list[Record]]:
    out: dict[str, list[Record]] = {}
    for r in records:
        out.setdefault(r['controller'], []).append(r)
    return out
