"""Write a study's outputs: DIR/report.md, DIR/results.json, DIR/figures/*.png (every file
written to a temporary name and renamed, :mod:`fara_studies.output`).

results.json holds every record, failed runs included (``error``: the exception's text, no
metrics); the study's own tables and figures use the runs that succeeded, and report.md lists
the failed runs after them."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
import platform

from fara_common.errors import DomainError
from fara_studies.common import Record, Study, joints, succeeded, table
from fara_studies.output import ResultsFile, write_text


def failures(records: Sequence[Record]) -> str:
    """Markdown section listing the failed runs ('' if none)."""
    failed = [r for r in records if r.get('error') is not None]
    if not failed:
        return ''
    rows = [[r['index'], r['controller'],
             '; '.join(f'{k} = {joints(v) if isinstance(v, list) else v}'
                       for k, v in ((k, r.get(k)) for k in r['settings'])),
             str(r['error']).replace('|', '\\|').replace('\n', ' ')] for r in failed]
    return '\n'.join(['', '', f'**Failed runs** ({len(failed)} of {len(records)}: they raised; '
                       'not in the tables and figures above)', '',
                       table(['run', 'law', 'settings', 'error'], rows)])


def _window(records: Sequence[Record], args: argparse.Namespace) -> str:
    """The metrics window as every printout names it, ``[2 s, 9.999 s]`` (a study's run ends
    one period before its duration), or ``[2 s, end of run]`` when the periods differ."""
    from fara_analysis.metrics import window_text
    from fara_studies.metrics import WINDOW_START_S
    from fara_studies.run_config import load_run_config

    default = load_run_config(config_dir=getattr(args, 'config_dir', None)).plant.dt_s
    dts = {(r.get('spec') or {}).get('plant', {}).get('dt_s', default) for r in records}
    if len(dts) == 1:
        return window_text((WINDOW_START_S, round(args.duration - dts.pop(), 9)))
    return f'[{WINDOW_START_S:g} s, end of run]'


def write(study: Study, records: Sequence[Record], args: argparse.Namespace, out: Path,
          results: ResultsFile, wall_s: float, where: str) -> Path:
    """Write the figures, report.md and the final results.json (``"partial": false``) into
    ``out``; returns the report's path."""
    try:
        ok = succeeded(records)
        shown = records if getattr(study, 'reports_failed', False) else ok
        body = (study.report(shown, args, out / 'figures') if ok else 'No run succeeded.') \
            + failures(records)
        extra = getattr(study, 'results_extra', None)
        results.write(partial=False, wall_time_s=wall_s, **(extra(records, args) if extra
                                                             else {}))
        command = results.head['command']
        header = [
            f'# fara study {study.name}',
            '',
            f'`{command}`',
            '',
            f'{len(records)} runs ({len(records) - len(ok)} failed) of {args.duration:g} s '
            f'simulated each, {where}; '
            f'{wall_s:.1f} s wall on {platform.node()} '
            f"({datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}). Control period 1 ms unless "
            f'a run says otherwise; RMSE (eq 31) over {_window(ok, args)}; '
            'chattering = mean |tau_k - tau_(k-1)| over the same window (N m per step). Every '
            'run, its settings and its metrics are in results.json.',
            '',
            '',
        ]
        path = out / 'report.md'
        write_text(path, '\n'.join(header) + body + '\n')
    except OSError as exc:
        raise DomainError(f'cannot write {out}: {exc.strerror or exc}') from exc
    return path
