"""A study's output directory: never mixed with an earlier output, written as the runs finish.

:func:`open_output` takes ``--out DIR``:

- DIR absent or an empty directory: the study writes there (DIR is created if absent);
- DIR holds anything (an earlier study's or ``fara compare``'s results.json and report.md, or
  any file): refused (:class:`DomainError`, one line) unless ``force``. With ``force`` the
  entries the study writes (:data:`OWN`: results.json, report.md, figures/) that exist are
  moved, untouched, into a new ``DIR/replaced-<UTC time>/``; every other file of DIR stays where
  it is. Nothing is removed, overwritten or mixed: the new figures/ holds only the new figures.

:class:`ResultsFile` keeps DIR/results.json current while the runs finish: every finished
record, in spec order, marked ``"partial": true``, rewritten at most every
:data:`PARTIAL_WRITE_INTERVAL_S` or :data:`WRITE_COST_FACTOR` times the last write's duration,
whichever is longer (a few thousand records are ~10 MB), and at once when asked (an
interrupt), so a stopped study keeps what it did; the final write marks it ``"partial":
false``. Every write goes to a temporary file in DIR and is renamed over the
target (:func:`write_atomic`), so a reader never sees half a file.
"""

from __future__ import annotations

from collections.abc import Callable
from datetime import UTC, datetime
import json
import os
from pathlib import Path
import time
from typing import Any

from fara_common.errors import DomainError

OWN = ('results.json', 'report.md', 'figures')
"""What a study writes into its directory."""
PARTIAL_WRITE_INTERVAL_S = 2.0
"""Least time between two partial writes of results.json (s)."""
WRITE_COST_FACTOR = 20.0
"""... and at least this many times the last write took (a big file costs <= 5 % of the time)."""


def write_atomic(path: Path, write: Callable[[Path], None]) -> None:
    """``write(tmp)`` to a temporary file beside ``path``, then rename it to ``path``."""
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    write_atomic(path, lambda tmp: tmp.write_text(text, encoding='utf-8'))


def _listing(names: list[str]) -> str:
    shown = ', '.join(names[:4])
    return shown + (f' and {len(names) - 4} more' if len(names) > 4 else '')


def open_output(out: Path, force: bool) -> Path | None:
    """Make ``out`` ready for a new study output (module docstring); returns the directory
    the replaced entries were moved to, or None. Raises :class:`DomainError`."""
    if out.exists() and not out.is_dir():
        raise DomainError(f'--out {out}: not a directory')
    if out.is_dir():
        try:
            names = sorted(p.name for p in out.iterdir())
        except OSError as exc:
            raise DomainError(f'--out {out}: cannot list it: {exc.strerror}') from None
        if names and not force:
            raise DomainError(
                f'--out {out} is not empty ({_listing(names)}); choose a new directory, or '
                'pass --force to replace its results.json, report.md and figures/ (the old '
                'ones are kept in DIR/replaced-<time>/)')
        own = [n for n in OWN if n in names]
        if own:
            return _move_aside(out, own)
        return None
    try:
        out.mkdir(parents=True)
    except OSError as exc:
        raise DomainError(f'--out {out}: cannot create it: {exc.strerror}') from None
    return None


def _move_aside(out: Path, names: list[str]) -> Path:
    stamp = datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')
    for n in range(1000):
        keep = out / (f'replaced-{stamp}' + (f'-{n}' if n else ''))
        try:
            keep.mkdir()
            break
        except FileExistsError:
            continue
        except OSError as exc:
            raise DomainError(f'--out {out}: cannot create {keep.name}: {exc.strerror}') \
                from None
    else:  # pragma: no cover - a thousand replacements within one second
        raise DomainError(f'--out {out}: no free replaced-{stamp}-N name')
    for name in names:
        try:
            os.rename(out / name, keep / name)
        except OSError as exc:
            raise DomainError(f'--out {out}: cannot move {name} to {keep.name}/: '
                              f'{exc.strerror}') from None
    return keep


class ResultsFile:
    """DIR/results.json as the runs finish (see the module docstring)."""

    def __init__(self, path: Path, head: dict[str, Any], total: int) -> None:
        self.path = path
        self.head = dict(head)
        self.total = total
        self.records: dict[int, dict[str, Any]] = {}
        self._last_write = -float('inf')
        self._write_cost = 0.0

    def add(self, position: int, record: dict[str, Any]) -> None:
        """Record the run at ``position`` (its place in the study's run list)."""
        self.records[position] = record
        wait = max(PARTIAL_WRITE_INTERVAL_S, WRITE_COST_FACTOR * self._write_cost)
        if time.monotonic() - self._last_write >= wait:
            self.write(partial=True)

    def runs(self) -> list[dict[str, Any]]:
        return [self.records[i] for i in sorted(self.records)]

    def write(self, partial: bool, **extra: Any) -> None:
        """Write every record so far (``extra``: more top-level fields)."""
        start = time.monotonic()
        data = {**self.head, 'partial': partial, 'runs_finished': len(self.records),
                'runs_planned': self.total, **extra, 'runs': self.runs()}
        try:
            write_text(self.path, json.dumps(data, indent=1, allow_nan=False) + '\n')
        except OSError as exc:
            raise DomainError(f'cannot write {self.path}: {exc.strerror or exc}') from None
        self._last_write = time.monotonic()
        self._write_cost = self._last_write - start
