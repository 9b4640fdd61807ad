"""``fara analyze`` (and the program ``fara_analyze``, which needs no ROS): metrics, Table 3 and
Figs 4-10 from bags recorded by ``fara_recorder``."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import json
from pathlib import Path
import sys
import time

from fara_analysis.errors import AnalysisError
from fara_common import __version__
from fara_common.cli.argtypes import parse_window, positive_float
from fara_common.cli.entry import run_program
from fara_common.cli.files import check_output_dir, check_output_file, write_text_atomically
from fara_common.cli.interrupts import raise_on_signals

DESCRIPTION = """\
Read one or more rosbag2 bags (MCAP storage) of the suite, one per controller, and print per
bag: RMSE of eq 31 over the window beside Table 3 of the paper, max |e| in the window,
settling time to the tolerance, the chattering (mean |tau_k - tau_(k-1)|) and max |tau|, the
observer's error against the plant's ground truth (raw and 10 ms mean), guard/saturation
fractions from /diagnostics, and the /joint_states rate and largest gap (from the header
stamps; also from the log times).
A bag that is not one run of one system is FLAGGED: a topic with more than one publisher (as
the recorder saw them), stamps going backwards, /robot_description received twice.
Then a Table-3 style Markdown table across the bags.

BAG is a bag directory (metadata.yaml + .mcap) or a bare .mcap file. A bag cut short (recorder
killed: no metadata.yaml or no MCAP summary) is read up to where it ends, with a warning.
"""

EPILOG = """\
examples:
  fara analyze runs/smc runs/proposed --plots figs --json metrics.json
  fara analyze runs/proposed --window 5,30 --tolerance 1e-4

exit status: 0 on success, 2 on bad input (missing or damaged bag, no /joint_states or
/reference, empty window), with one line on stderr.
"""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """``fara analyze``."""
    _arguments(sub.add_parser(
        'analyze',
        help='metrics, Table 3 and Figs 4-10 from recorded bags',
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    ), 'fara analyze')


def build_parser() -> argparse.ArgumentParser:
    """``fara_analyze``: the same command as a program of its own (no ROS needed)."""
    p = argparse.ArgumentParser(prog='fara_analyze', description=DESCRIPTION,
                                epilog=EPILOG.replace('fara analyze', 'fara_analyze'),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--version', action='version', version=f'fara_analyze {__version__}')
    _arguments(p, 'fara_analyze')
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``fara_analyze``; returns the exit status. This module imports no NumPy: the
    handlers of SIGINT, SIGTERM and SIGHUP are installed before the analysis is imported."""
    return run_program('fara_analyze', build_parser, argv)


def _arguments(p: argparse.ArgumentParser, prog: str) -> None:
    """The options of ``fara analyze`` and ``fara_analyze`` (``prog``: how its lines name
    it)."""
    from fara_analysis import report

    p.set_defaults(prog_name=prog)
    p.add_argument('bags', nargs='+', metavar='BAG',
                   help='bag directory or .mcap file; several bags are compared '
                   '(one per controller)')
    p.add_argument('--json', metavar='PATH',
                   help='write the metrics as JSON to PATH (a list, one object per bag)')
    p.add_argument('--plots', metavar='DIR', help='write Figs 4-10 as PNG files into DIR')
    p.add_argument('--markdown', metavar='PATH', help='also write the Table-3 table to PATH')
    p.add_argument('--window', type=parse_window, default=None,
                   metavar='T0,T1', help='RMSE / max |e| window in s, T1 a number or "end" '
                   '(default: 2,end as in Table 3; 0,end, with a note, for a bag that ends '
                   'before 2 s)')
    p.add_argument('--tolerance', type=positive_float, default=report.DEFAULT_TOLERANCE_RAD,
                   metavar='RAD', help='settling tolerance on |e| in rad (default: %(default)g)')
    p.set_defaults(func=run)


def _write(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all (a full disk leaves no empty or truncated file)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AnalysisError(f'cannot write {path}: {exc.strerror}') from exc
    write_text_atomically(path, text)


def _default_window(runs: list, prog: str) -> tuple[float, float | None]:
    """Table 3's window, [2 s, end], unless a bag ends before it starts: then [0 s, end] for
    every bag (one window across the table), with a note saying why."""
    from fara_analysis import report

    t0 = report.DEFAULT_WINDOW_S[0]
    short = [r for r in runs if r.t_s[-1] < t0]
    if not short:
        return report.DEFAULT_WINDOW_S
    ends = ', '.join(f'{r.name} ({r.t_s[-1]:.3f} s)' for r in short)
    print(f'{prog}: note: {"the bag" if len(short) == 1 else "the bags"} {ends} '
          f'{"ends" if len(short) == 1 else "end"} before the default window starts (Table '
          f'3\'s [{t0:g} s, end]): RMSE and max |e| are over [0 s, end], the start-up '
          'transient included (--window chooses another)', file=sys.stderr)
    return 0.0, None


def run(args: argparse.Namespace) -> int:
    with raise_on_signals():  # SIGTERM: one line and exit 143, no temporary file left
        return _analyze(args)


def _analyze(args: argparse.Namespace) -> int:
    from fara_analysis import report
    from fara_analysis.bag import read_bag

    prog = args.prog_name
    for option, path in (('--json', args.json), ('--markdown', args.markdown)):
        if path:
            check_output_file(path, option)  # before any bag is read; nothing created
    if args.plots:
        check_output_dir(args.plots, '--plots')
    runs = []
    for bag in args.bags:
        r = read_bag(bag)
        for w in r.warnings:
            print(f'{prog}: warning: {w}', file=sys.stderr)
        runs.append(r)
    window = args.window if args.window is not None else _default_window(runs, prog)
    summaries = [report.analyze_run(r, window, args.tolerance) for r in runs]
    for s in summaries:
        for problem in s['integrity_problems']:
            print(f"{prog}: FLAGGED {s['bag']}: {problem}", file=sys.stderr)
    for s in summaries:
        print(report.format_summary(s))
        print()
    if window == report.DEFAULT_WINDOW_S:  # the default windows: what they are and why
        print('\n'.join(report.note_lines()).lstrip() + '\n')
    table = report.table3_markdown(summaries)
    print(table)
    if args.json:
        _write(Path(args.json), json.dumps(summaries, indent=2) + '\n')
        print(f'{prog}: metrics written to {args.json}', file=sys.stderr)
    if args.markdown:
        _write(Path(args.markdown), table + '\n')
    if args.plots:
        from fara_analysis.figures import make_figures

        start = time.perf_counter()
        drawn = make_figures(runs, args.plots, window)
        print(f'{prog}: {len(drawn)} figures written to {args.plots} '
              f'({time.perf_counter() - start:.1f} s)', file=sys.stderr)
    return 0
