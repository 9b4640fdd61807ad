"""``fara study NAME``: a study of many offline runs, spread over processes or a Dask cluster."""

from __future__ import annotations

import argparse
from pathlib import Path
import shlex
import sys
import time

from fara_bringup.bringup import MAX_DURATION_S
from fara_bringup.commands.argtypes import duration
from fara_bringup.progress import ProgressBar
from fara_bringup.study import STUDIES
from fara_bringup.study import report as study_report
from fara_bringup.study.metrics import WINDOW_START_S
from fara_bringup.study.runner import check_all, default_jobs, run_all
from fara_controller.laws import LAWS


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
        'and report.md) and the others go on; the study then exits 1.',
    )
    studies = p.add_subparsers(dest='study', metavar='NAME', required=True)
    for study in STUDIES.values():
        text = study.help.replace('%', '%%')  # argparse %-formats help ("+20 % mass")
        q = studies.add_parser(study.name, help=text, description=text)
        q.add_argument('--out', required=True, metavar='DIR', help='output directory')
        q.add_argument('--jobs', type=positive_int, default=None, metavar='N',
                       help=f'local worker processes (default: the core count, {default_jobs()})')
        q.add_argument('--duration', type=duration, default=study.default_duration_s,
                       metavar='SECONDS',
                       help=f'simulated time per run: more than the RMSE window start '
                       f'({WINDOW_START_S:g} s) plus one control step, at most {MAX_DURATION_S:g} '
                       f's (default {study.default_duration_s:g} s)')
        q.add_argument('--laws', type=laws_list, default=study.default_laws, metavar='LIST',
                       help=f'laws to run (default {",".join(study.default_laws)})')
        q.add_argument('--scheduler', metavar='ADDRESS',
                       help='send the runs to this Dask distributed scheduler (tcp://host:port) '
                       'instead of local processes')
        q.add_argument('--config-dir', metavar='DIR', help="directory with the nodes' "
                       "parameter files (default: the suite's config/)")
        study.add_arguments(q)
        q.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    study = STUDIES[args.study]
    specs = study.specs(args)
    if args.config_dir:
        from dataclasses import replace
        specs = [replace(s, config_dir=args.config_dir) for s in specs]
    check_all(specs)  # every run's settings and duration, before any work
    report_dir = Path(args.out)
    study_report.prepare(report_dir)
    jobs = args.jobs or default_jobs()
    where = (f'Dask scheduler {args.scheduler}' if args.scheduler
             else f'{min(jobs, len(specs))} local process(es)')
    bar = ProgressBar(f'fara study {study.name} ({where})', len(specs), unit='runs')
    start = time.perf_counter()
    records = run_all(specs, jobs, args.scheduler, bar, checked=True)
    bar.finish()
    wall = time.perf_counter() - start
    command = 'fara ' + ' '.join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == [
        'study'] else f'fara study {study.name} --out {args.out}'
    path = study_report.write(study, records, args, report_dir, command, wall, where)
    print(f'fara study {study.name}: {len(records)} runs in {wall:.1f} s; report: {path}')
    failed = [r for r in records if r.get('error') is not None]
    if failed:
        first = failed[0]
        print(f'fara study {study.name}: {len(failed)} of {len(records)} runs failed (first: run '
              f"{first['index']}, {first['controller']}: {first['error']}); see {path}",
              file=sys.stderr)
        return 1
    return 0
