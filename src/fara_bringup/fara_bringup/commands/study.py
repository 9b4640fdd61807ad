"""``fara study NAME``: a study of many offline runs, spread over processes or a Dask cluster.

Order of work, so that a bad input costs nothing: options, then every run's settings, then the
scheduler (a bad or unreachable address: one line, exit 2, nothing written), then ``--out``
(:func:`~fara_studies.output.open_output`), then the runs. The runs' records go to
OUT/results.json as they finish; SIGINT or SIGTERM stops the study within a second or so
(:class:`~fara_studies.runner.Runner`), leaves that file (``"partial": true``) and exits
128 + the signal number with one line.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
import shlex
import signal
import sys
import time
from typing import Any

from fara_bringup.bringup import MAX_DURATION_S
from fara_bringup.commands.argtypes import duration
from fara_common.cli.progress import ProgressBar
from fara_common.ros.signals import Interrupted
from fara_controller.laws import LAWS
from fara_studies import report as study_report
from fara_studies.common import Study
from fara_studies.metrics import WINDOW_START_S
from fara_studies.output import ResultsFile, open_output
from fara_studies.runner import (
    Runner,
    WorkerLostError,
    check_address,
    check_all,
    default_jobs,
)
from fara_studies.studies import STUDIES


def laws_list(text: str) -> tuple[str, ...]:
    """``'smc,proposed'`` -> known law names (argparse type)."""
    names = tuple(n.strip() for n in text.split(',') if n.strip())
    bad = [n for n in names if n not in LAWS]
    if not names or bad:
        raise argparse.ArgumentTypeError(
            f'expected a comma-separated subset of {",".join(LAWS)}, got {text!r}')
    return names


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected an integer, got {text!r}') from None
    if v < 1:
        raise argparse.ArgumentTypeError(f'expected an integer >= 1, got {text!r}')
    return v


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        'study', help='run a study of many offline runs and write its report',
        description='Run one study (many offline closed-loop runs, in parallel) and write '
        'OUT/report.md, OUT/results.json ({"study": NAME, "runs": [...]}: one record per run '
        'with its controller, settings and metrics, or its error) and OUT/figures/*.png. Every '
        'option and every run is checked before any run starts (a bad one: one line, exit 2, '
        'nothing written). A run that raises is recorded as failed (its error in results.json '
        'and report.md) and the others go on; the study then exits 1. results.json is written '
        'as the runs finish ("partial": true until the last); SIGINT or SIGTERM stops the '
        'study, keeps that file and exits 130 or 143. OUT must be new or empty; --force '
        'moves an earlier results.json, report.md and figures/ in OUT to OUT/replaced-<time>/ '
        '(nothing is deleted).',
    )
    studies = p.add_subparsers(dest='study', metavar='NAME', required=True)
    for study in STUDIES.values():
        # argparse %-formats a sub-command's help (not its description): "20 % mass".
        q = studies.add_parser(study.name, help=study.help.replace('%', '%%'),
                               description=study.help)
        q.add_argument('--out', required=True, metavar='DIR', help='output directory (new or '
                       'empty, unless --force)')
        q.add_argument('--force', action='store_true',
                       help='use a non-empty --out: its results.json, report.md and figures/ '
                       'are moved to DIR/replaced-<time>/, every other file stays')
        q.add_argument('--jobs', type=positive_int, default=None, metavar='N',
                       help=f'local worker processes (default: the core count, {default_jobs()})')
        q.add_argument('--duration', type=duration, default=study.default_duration_s,
                       metavar='SECONDS',
                       help=f'simulated time per run: more than the RMSE window start '
                       f'({WINDOW_START_S:g} s) plus one control step, at most {MAX_DURATION_S:g} '
                       f's (default {study.default_duration_s:g} s)')
        q.add_argument('--controllers', dest='laws', type=laws_list,
                       default=study.default_laws, metavar='LIST',
                       help=f'comma-separated laws to run (default: '
                       f'{",".join(study.default_laws)})')
        q.add_argument('--laws', dest='laws', type=laws_list, default=argparse.SUPPRESS,
                       help=argparse.SUPPRESS)  # the name it had: --controllers, as fara compare

        q.add_argument('--scheduler', metavar='ADDRESS',
                       help='send the runs to this Dask distributed scheduler (tcp://HOST:PORT) '
                       'instead of local processes')
        q.add_argument('--config-dir', metavar='DIR', help="directory with the nodes' "
                       "parameter files (default: the suite's config/)")
        study.add_arguments(q)
        q.set_defaults(func=run)


def _command(study: Study, args: argparse.Namespace) -> str:
    if sys.argv[1:2] == ['study']:
        return 'fara ' + ' '.join(shlex.quote(a) for a in sys.argv[1:])
    return f'fara study {study.name} --out {args.out}'


def run(args: argparse.Namespace) -> int:
    study = STUDIES[args.study]
    if args.scheduler is not None:
        check_address(args.scheduler)  # its form, before any work
    specs = study.specs(args)
    if args.config_dir:
        specs = [replace(s, config_dir=args.config_dir) for s in specs]
    check_all(specs)  # every run's settings and duration, before any work
    planned = getattr(study, 'planned_runs', lambda a, s: len(s))(args, specs)
    out = Path(args.out)
    command = _command(study, args)
    with Runner(args.jobs, args.scheduler) as runner:  # reaches the scheduler, or one line
        kept = open_output(out, args.force)
        if kept is not None:
            print(f'fara study {study.name}: --force: the earlier outputs of {out} are now in '
                  f'{kept}', file=sys.stderr)
        where = runner.where if args.scheduler else \
            f'{min(runner.jobs, planned)} local process(es)'
        results = ResultsFile(out / 'results.json', {'study': study.name, 'command': command,
                                                       'where': where}, planned)
        results.write(partial=True)
        bar = ProgressBar(f'fara study {study.name} ({where})', planned, unit='runs')

        def finished(i: int, record: dict[str, Any]) -> None:
            results.add(i, record)
            bar(len(results.records))

        def replan(total: int) -> None:  # a study that knows its run count only as it goes
            results.total = bar.total = total

        start = time.perf_counter()
        try:
            if hasattr(study, 'execute'):
                records = study.execute(runner, specs, args, finished, replan)
            else:
                records = runner.run(specs, finished)
        except (Interrupted, WorkerLostError) as exc:
            bar.finish()
            wall = time.perf_counter() - start
            signum = exc.signum if isinstance(exc, Interrupted) else None
            results.write(partial=True, wall_time_s=wall,
                          interrupted=signal.Signals(signum).name if signum else None,
                          error=None if signum else str(exc))
            kept_text = (f'{len(results.records)} of {planned} runs finished, kept in '
                         f'{results.path} (partial)')
            if signum is None:
                print(f'fara study {study.name}: error: {exc}; {kept_text}', file=sys.stderr)
                return 1
            print(f'fara study {study.name}: interrupted by {signal.Signals(signum).name}; '
                  f'{kept_text}', file=sys.stderr)
            return 128 + signum
        bar.finish()
        wall = time.perf_counter() - start
        path = study_report.write(study, records, args, out, results, wall, where)
    print(f'fara study {study.name}: {len(records)} runs in {wall:.1f} s; report: {path}')
    if runner.signum is not None:  # came while the report was written: it is complete
        print(f'fara study {study.name}: interrupted by {signal.Signals(runner.signum).name} '
              'after the last run; the report is complete', file=sys.stderr)
        return 128 + runner.signum
    failed = [r for r in records if r.get('error') is not None]
    if failed:
        first = failed[0]
        print(f'fara study {study.name}: {len(failed)} of {len(records)} runs failed (first: run '
              f"{first['index']}, {first['controller']}: {first['error']}); see {path}",
              file=sys.stderr)
        return 1
    return 0
