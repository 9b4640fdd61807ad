"""``fara compare``: the paper's comparison over ROS 2: three runs, their bags, one report."""

from __future__ import annotations

import argparse
from datetime import UTC, datetime
import json
import os
from pathlib import Path
import platform
import shlex
import shutil
import sys
import tempfile
import time
from typing import Any

import numpy as np

from fara_analysis import metrics, report
from fara_analysis.bag import read_bag
from fara_analysis.integrity import MIN_REAL_TIME_FACTOR
from fara_bringup import deviations
from fara_bringup.bringup import MAX_DURATION_S, RunRequest
from fara_bringup.bringup import run as run_suite
from fara_bringup.commands.argtypes import duration
from fara_bringup.domains import lease_domain
from fara_bringup.errors import BringupError
from fara_common.cli import files
from fara_common.cli.argtypes import unit_interval
from fara_common.cli.interrupts import raise_on_signals
from fara_common.cli.progress import ProgressBar
from fara_common.contract import LOCKSTEP, MODES
from fara_common.errors import FaraError
from fara_common.ros.signals import Interrupted, blocked_signals
from fara_controller.config import GAIN_GROUPS
from fara_controller.laws import LAWS, PAPER_LAWS
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config, with_controller

ORDER: tuple[str, ...] = (*PAPER_LAWS, *(law for law in LAWS if law not in PAPER_LAWS))
"""Controllers in the order of Table 3 (its laws, the largest RMSE first), then the others."""
GUARDED = frozenset(name for name, spec in LAWS.items() if spec.guarded)
"""The laws with a singularity guard (the others' guard column is n/a, not zeros)."""


def _names(laws: tuple[str, ...]) -> str:
    labels = [LAWS[law].label for law in laws]
    return labels[0] if len(labels) == 1 else ', '.join(labels[:-1]) + ' and ' + labels[-1]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        'compare',
        help=f'run {_names(PAPER_LAWS)} over ROS 2 and write the comparison report',
        description='Run the controllers one after the other over ROS 2 (the node suite '
        'of fara run, lockstep by default), record OUT/bags/<controller>/, analyse the bags and '
        'write OUT/report.md (Table 3 beside the paper: values and ratios; the gains used; the '
        'deviations from the printed paper; Figs 4-10 embedded), OUT/results.json and '
        'OUT/figures/*.png, then print the table. The offline loop is run too, as a check that '
        'the ROS runs reproduce it. The runs use a ROS domain of their own (leased on this '
        'host). Everything is written into a staging directory beside OUT and renamed to OUT '
        'at the end, with the mode your umask gives; an earlier OUT (--force) stays as it was '
        'until then. If the comparison fails or is stopped (SIGINT: exit 130, SIGTERM: 143) '
        'the bags of the runs that finished are kept in OUT/bags (when OUT is new), with '
        'OUT/INCOMPLETE.txt; nothing else is left. OUT may be a symbolic link: the results '
        'go to its target.',
    )
    p.add_argument('--duration', type=duration, default=30.0, metavar='SECONDS',
                   help='length of each run, more than the RMSE window start (2 s) and at most '
                   f'{MAX_DURATION_S:g} s (default 30 s, as in the paper)')
    p.add_argument('--out', required=True, metavar='DIR', help='output directory')
    p.add_argument('--mode', choices=MODES, default=LOCKSTEP,
                   help='plant mode (default lockstep: deterministic, as fast as possible)')
    p.add_argument('--controllers', default=','.join(PAPER_LAWS), metavar='LIST',
                   help=f'comma-separated laws of {",".join(ORDER)} (default: '
                   f'{",".join(PAPER_LAWS)}, the laws of Table 3)')
    p.add_argument('--processes', action='store_true',
                   help='start the nodes as separate OS processes (as ros2 run would)')
    p.add_argument('--min-real-time-factor', type=unit_interval, metavar='RATIO',
                   default=MIN_REAL_TIME_FACTOR,
                   help='realtime: a run fails if it simulated less than this share of its '
                   'wall time (as fara run); 0 accepts any (default %(default)g)')
    p.add_argument('--force', action='store_true',
                   help='replace OUT if it is an earlier output of fara compare')
    p.add_argument('--config-dir', metavar='DIR',
                   help="directory with the nodes' parameter files (default: the suite's config/)")
    p.set_defaults(func=run)


def _controllers(text: str) -> list[str]:
    names = [c.strip() for c in text.split(',') if c.strip()]
    bad = [c for c in names if c not in ORDER]
    if bad or not names:
        raise BringupError(f'--controllers: unknown controller(s) {", ".join(bad) or "(none)"}; '
                           f'choose from {", ".join(ORDER)}')
    return [c for c in ORDER if c in names]


MARKER = '.fara-compare'
"""File in every output of fara compare (finished or kept after an interrupt), so that
``--force`` knows it may replace the directory."""


def _is_ours(out: Path) -> bool:
    return (out / 'results.json').is_file() or (out / MARKER).is_file()


def _check_out(out: Path, force: bool, given: str) -> None:
    """Refuse an --out that cannot be written or replaced, before any work (``out``: the
    directory :func:`fara_common.cli.files.results_dir` made of ``given``)."""
    if out.exists():
        if not out.is_dir():
            raise BringupError(f'--out {given} is a file, not a directory; choose another --out')
        if not force:
            raise BringupError(f'{given} exists; pass --force to replace it or choose another '
                               '--out')
        if not _is_ours(out) and any(out.iterdir()):
            raise BringupError(f'{given} exists and is not a fara compare output; not replacing '
                               'it')
    parent = next((p for p in out.parents if p.exists()), Path('/'))
    if not parent.is_dir():
        raise BringupError(f'cannot create {given}: {parent} is not a directory')
    if not os.access(parent, os.W_OK | os.X_OK):
        raise BringupError(f'cannot create {given}: {parent} is not writable')


def _check_duration(duration_s: float, cfg) -> None:
    """At least one control step, and past the start of the RMSE window (else the analysis of
    the bags would fail after all three runs)."""
    t0 = report.DEFAULT_WINDOW_S[0]
    dt = cfg.plant.dt_s
    if duration_s < dt or duration_s <= t0:
        raise BringupError(f'--duration must exceed the RMSE window start ({t0:g} s) and one '
                           f'control step ({dt:g} s), got {duration_s:g} s')


def _offline_check(cfg, law: str, duration_s: float, bag_q: np.ndarray) -> dict[str, Any]:
    """Run the offline loop for ``law`` and compare its trajectory with the bag's."""
    c = with_controller(cfg, law)
    loop = ClosedLoop(c.plant, c.observer, c.controller)
    rec = loop.run(duration_s, final_state=True)  # states 0..N, as the bag
    n = min(rec.q_rad.shape[0], bag_q.shape[0])
    return {
        'rmse_rad': metrics.rmse(rec.t_s, rec.q_rad - rec.q_ref_rad, 2.0).tolist()
        if rec.t_s[-1] >= 2.0 else None,
        'max_abs_dq_vs_bag_rad': float(np.abs(rec.q_rad[:n] - bag_q[:n]).max()),
        'wall_time_s': rec.wall_time_s,
    }


def _gains_markdown(cfg) -> str:
    raw = cfg.raw
    lines = ['| node | parameter | value |', '|---|---|---|']
    for key in ('controller',):
        for name, value in raw[key].items():
            if '.' in name and name.split('.', 1)[0] in GAIN_GROUPS:
                lines.append(f'| fara_controller | `{name}` | `{value}` |')
    for name in ('torque_limits_nm', 'use_observer'):
        if name in raw['controller']:
            lines.append(f"| fara_controller | `{name}` | `{raw['controller'][name]}` |")
    for name, value in raw['observer'].items():
        lines.append(f'| fara_observer | `{name}` | `{value}` |')
    for name in ('q0_rad', 'qd0_rad_s', 'dt_s', 'substeps', 'coulomb_nm', 'viscous_nms',
                 'disturbance_amplitude_nm', 'disturbance_omega_rad_s', 'mass_error',
                 'torque_limits_nm', 'encoder_bits'):
        if name in raw['plant']:
            lines.append(f"| fara_plant | `{name}` | `{raw['plant'][name]}` |")
    return '\n'.join(lines)


def _fmt3(values: Any, fmt: str = '{:.3g}') -> str:
    if values is None:
        return '-'
    return ', '.join('-' if v is None else fmt.format(v) for v in values)


def _realtime_sections(mode: str, summaries, checks) -> list[str]:
    """In realtime: Table 3 beside the lockstep one (the offline loop, which a lockstep run
    reproduces to the last digit) and how well the loop kept up."""
    if mode != 'realtime':
        return []
    lockstep = {law: c['rmse_rad'] for law, c in checks.items()}
    return [
        '## Table 3 in realtime beside lockstep',
        '',
        report.table3_beside_markdown(summaries, lockstep),
        '',
        'Lockstep: the offline loop of the same configuration (a lockstep ROS run reproduces '
        'it to the last digit, `test/bringup/test_one_number.py`).',
        '',
        '## Realtime loop: states acted on, latency, stalls',
        '',
        report.loop_timing_markdown(summaries),
        '',
        'Latency: log time of /reference k minus log time of /joint_states k at the recorder. '
        'Largest stall: largest interval between /joint_states log times. Plant: its '
        '/diagnostics counters (stretches, stretched_s, max_late_ms).',
        '',
    ]


def _report(args, summaries, checks, cfg, figures, runs_info, out: Path) -> str:
    now = datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')
    first = summaries[0]
    run_w = metrics.window_text(first['run_window_s'])
    obs_w = (metrics.window_text(first['observer_window_s'])
             if first.get('observer_window_s') else '[1 s, end]')
    cmd = ('fara ' + ' '.join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:]
           else 'fara compare')
    lines = [
        '# FARA-AT2: fixed-time sliding-mode control with active disturbance rejection',
        '',
        f'Table 3 and Figs 4-10 of Nguyen et al., *Machines* 2023, 11(2), 140, '
        f'over ROS 2 ({args.mode} mode, '
        f'{"separate processes" if args.processes else "one process"}'
        f'), {args.duration:g} s per controller. Made {now} on {platform.node()} '
        f'({platform.machine()}, Python {platform.python_version()}) by `{cmd}`.',
        '',
        '## Table 3: RMSE of eq 31 (rad), ours beside the paper',
        '',
        report.table3_markdown(summaries),
        '',
        *_realtime_sections(args.mode, summaries, checks),
        '## Chattering, saturation, observer and timing',
        '',
        report.WINDOWS_NOTE[0].upper() + report.WINDOWS_NOTE[1:] + '.',
        '',
        f'| controller | chattering over {run_w} (N m per step) | max \\|tau\\| (N m) '
        '| guard active (fraction of steps) | saturated (fraction of steps) '
        f'| observer RMS error over {obs_w}, raw / 10 ms mean (N m) | /joint_states rate (Hz) '
        '| largest gap (ms) |',
        '|---|---|---|---|---|---|---|---|',
    ]
    for s in summaries:
        lines.append(
            f"| {s['label']} | {_fmt3(s['mean_abs_dtau_nm'])} | {_fmt3(s['max_abs_tau_nm'])} "
            f"| {_fmt3(s['guard_active_fraction'], '{:.3f}') if s['label'] in GUARDED else 'n/a'} "
            f"| {_fmt3(s['saturated_fraction'], '{:.4f}')} "
            f"| {_fmt3(s['observer_rms_error'])} / {_fmt3(s['observer_rms_error_smoothed'])} "
            f"| {s['joint_states_rate_hz'] or 0:.1f} | {s['max_gap_ms'] or 0:.3g} |")
    lines += [
        '',
        'The guard fraction is the share of control steps on which the proposed law replaced '
        '|Y| by epsilon (eq 17); SMC and NFTSMC have no guard (n/a). The observer error compares '
        '/disturbance_estimate with the plant\'s ground truth on /disturbance_truth.',
        '',
        '## The ROS runs reproduce the offline loop',
        '',
        '| controller | offline RMSE (rad) | max \\|q_ROS - q_offline\\| (rad) '
        '| ROS run: simulated / wall (s), real-time factor |',
        '|---|---|---|---|',
    ]
    for s in summaries:
        c, info = checks.get(s['controller']), runs_info[s['controller']]
        lines.append(
            f"| {s['controller']} | {_fmt3(c and c['rmse_rad'])} | "
            f"{'-' if c is None else format(c['max_abs_dq_vs_bag_rad'], '.3g')} | "
            f"{info['sim_time_s']:.3f} / {info['wall_time_s']:.2f}, "
            f"{info['real_time_factor']:.2f} |")
    if args.mode == 'realtime':
        lines += ['', 'Realtime runs are not deterministic: the offline columns are only a guide.']
    lines += [
        '',
        '## Gains and settings in effect',
        '',
        'Proposed law and observer: Table 2 of the paper (epsilon is our singularity guard). '
        'SMC and NFTSMC: the paper gives none; ours use the same switching gain, as the paper '
        'says (docs/paper.md, "Baseline gains", gives the choice and a sensitivity sweep).',
        '',
        _gains_markdown(cfg),
        '',
        '## Deviations from the printed paper in effect',
        '',
        deviations.markdown(),
        '',
        '## Figures',
        '',
    ]
    for fig in figures:
        rel = fig.path.relative_to(out)
        lines += [f'![{fig.path.stem}]({rel.as_posix()})', '', fig.caption, '']
    return '\n'.join(lines) + '\n'


def run(args: argparse.Namespace) -> int:
    laws = _controllers(args.controllers)
    out = files.results_dir(args.out)  # a link: its target; '.': refused
    cfg = load_run_config(config_dir=args.config_dir)  # validate before anything starts
    _check_duration(args.duration, cfg)
    _check_out(out, args.force, args.out)
    replacing = out.exists()
    finished: list[str] = []
    published = False
    with raise_on_signals() as signals:  # outside the ROS runs (which stop themselves)
        made = files.make_parents(out.parent)
        # Everything is written into a staging directory beside OUT and renamed at the end, so
        # an earlier OUT stays whole until the new one is.
        staging = Path(tempfile.mkdtemp(prefix=f'.{out.name}.partial-', dir=out.parent))
        (staging / MARKER).write_text('made by fara compare\n', encoding='utf-8')
        lease = None
        try:
            lease = lease_domain()  # a ROS domain of its own: no other fara run can mix in
            print(f'fara compare: ROS domain {lease.domain_id} (a domain of its own)',
                  file=sys.stderr)
            _compare(args, laws, cfg, staging, out, lease.domain_id, finished)
            with blocked_signals():  # the two renames of publish go through together
                files.publish(staging, out)
                published = True
        except (Interrupted, FaraError, OSError) as exc:
            signals.disarm()
            if published:  # the signal came while publishing: the results are complete
                kept = f'the results are complete in {args.out}'
            else:
                kept = _keep_finished(staging, out, args.out, replacing, finished, exc, made)
            if isinstance(exc, Interrupted):
                print(f'fara compare: {exc}: stopped; {kept}', file=sys.stderr)
                return exc.exit_status
            why = exc if isinstance(exc, FaraError) else f'cannot write the results: {exc}'
            raise BringupError(f'{why}; {kept}') from None
        except BaseException:
            signals.disarm()
            shutil.rmtree(staging, ignore_errors=True)
            files.remove_empty(made)
            raise
        finally:
            if lease is not None:
                lease.release()
    print(f'\nfara compare: wrote {args.out}/report.md, results.json and figures/')
    return 0


def _keep_finished(staging: Path, out: Path, shown: str, replacing: bool, finished: list[str],
                   exc: BaseException, made: list[Path]) -> str:
    """After a failure or an interrupt: keep the bags of the runs that finished as OUT (when
    OUT is new; an OUT being replaced stays as it was) and say what was kept."""
    if replacing or not finished:
        shutil.rmtree(staging, ignore_errors=True)
        files.remove_empty(made)
        return f'{shown} left as it was' if replacing else 'nothing written'
    for entry in list((staging / 'bags').iterdir()):
        if entry.name not in finished:  # the run that was cut short or failed
            shutil.rmtree(entry, ignore_errors=True)
    for entry in list(staging.iterdir()):
        if entry.name not in ('bags', MARKER):
            shutil.rmtree(entry, ignore_errors=True) if entry.is_dir() else entry.unlink()
    when = datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')
    (staging / 'INCOMPLETE.txt').write_text(
        f'fara compare stopped on {when} ({exc}) after the runs of {", ".join(finished)}; '
        f'their bags are in bags/ (fara analyze reads them). No report. '
        f'fara compare --out {shown} --force replaces this directory.\n', encoding='utf-8')
    try:
        files.publish(staging, out)
    except FaraError:
        shutil.rmtree(staging, ignore_errors=True)
        files.remove_empty(made)
        return 'nothing written'
    return f'the bags of {", ".join(finished)} are in {shown}/bags (no report)'


def _compare(args: argparse.Namespace, laws: list[str], cfg, out: Path, final: Path,
             domain_id: int, finished: list[str]) -> None:
    """The three runs, their analysis and the report, written into ``out``; each run that
    finished is appended to ``finished``."""
    (out / 'bags').mkdir()
    runs_info: dict[str, dict[str, float]] = {}
    bags = []
    for i, law in enumerate(laws, start=1):
        bag = out / 'bags' / law
        bar = ProgressBar(f'fara compare [{i}/{len(laws)}] {law:<8}', args.duration)
        try:
            outcome = run_suite(RunRequest(law, args.mode, args.duration, bag,
                                           Path(args.config_dir) if args.config_dir else None,
                                           domain_id=domain_id,
                                           min_real_time_factor=args.min_real_time_factor),
                                processes=args.processes, progress=bar)
        finally:
            bar.finish()
        runs_info[law] = {'sim_time_s': outcome.sim_time_s, 'wall_time_s': outcome.wall_time_s,
                          'real_time_factor': outcome.real_time_factor}
        bags.append(bag)
        finished.append(law)
    print('fara compare: analysing the bags', file=sys.stderr)
    data = [read_bag(b) for b in bags]
    for d in data:
        for w in d.warnings:
            print(f'fara compare: warning: {w}', file=sys.stderr)
    summaries = [report.analyze_run(d) for d in data]
    for s, law in zip(summaries, laws):
        s['bag'] = str(final / 'bags' / law)  # where it will be, not the staging directory
    checks = {}
    # every mode: a realtime run is compared with the lockstep offline loop too
    print('fara compare: offline check', file=sys.stderr)
    for law, d in zip(laws, data):
        checks[law] = _offline_check(cfg, law, args.duration, d.q)
    from fara_analysis.figures import make_figures

    start = time.perf_counter()
    figures = make_figures(data, out / 'figures')
    print(f'fara compare: {len(figures)} figures in {time.perf_counter() - start:.1f} s',
          file=sys.stderr)
    results = {
        'mode': args.mode, 'duration_s': args.duration, 'processes': args.processes,
        'runs': summaries, 'offline_check': checks, 'ros_runs': runs_info,
    }
    (out / 'results.json').write_text(json.dumps(results, indent=2) + '\n', encoding='utf-8')
    (out / 'report.md').write_text(
        _report(args, summaries, checks, cfg, figures, runs_info, out), encoding='utf-8')
    print(report.table3_markdown(summaries))
