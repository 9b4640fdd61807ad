"""Per-bag metrics (the offline loop's figures, from a recorded run) and the Table-3 comparison.

Every number comes from :mod:`fara_analysis.metrics`. Samples are matched by stamp: the
tracking error of step k is ``q_k - q_d(t_k)`` with ``q_k`` from ``/joint_states`` and
``q_d(t_k)`` from ``/reference`` of the same stamp; the observer error ``psi_hat_k - psi_k``
pairs ``/disturbance_estimate`` and ``/disturbance_truth`` the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math
import textwrap
from typing import Any

import numpy as np

from fara_analysis import integrity, metrics
from fara_analysis.bag import RunData, align
from fara_analysis.errors import AnalysisError
from fara_analysis.loop_timing import fell_behind_text, format_loop_timing, loop_timing
from fara_common.errors import DomainError
from fara_common.mathutil import FloatArray

DEFAULT_WINDOW_S = metrics.TABLE3_WINDOW_S
"""RMSE window of eq 31 / Table 3: [2 s, end] (the one ``fara offline`` uses)."""
DEFAULT_TOLERANCE_RAD = 1e-3
"""Settling tolerance on |e| (rad)."""
OBSERVER_WINDOW_START_S = 1.0
"""The observer error is taken over t >= 1 s (after the USOSMDO's own transient), as offline."""
OBSERVER_SMOOTH_S = 0.010
"""Moving-average length of the smoothed observer error (10 ms)."""


@dataclass(frozen=True)
class Tracking:
    """The samples of a run that have both ``/joint_states`` and ``/reference``."""

    t_s: FloatArray
    q: FloatArray
    qd: FloatArray
    q_d: FloatArray
    qd_d: FloatArray
    tau: FloatArray
    """Torque command tau_k (``/reference`` effort), N m; NaN if not recorded."""

    @property
    def error(self) -> FloatArray:
        """Tracking error e = q - q_d (rad)."""
        return self.q - self.q_d


@dataclass(frozen=True)
class ObserverTrack:
    """Samples with both ``/disturbance_estimate`` and ``/disturbance_truth``."""

    t_s: FloatArray
    psi_hat: FloatArray
    psi: FloatArray


def tracking(run: RunData) -> Tracking:
    """The tracking samples of ``run``; AnalysisError without ``/reference``.

    The position is the true one (``/disturbance_truth`` position, eq 31's "real joint
    angle") where the truth was recorded for every tracked step, else the measured one of
    ``/joint_states`` (the same under ideal sensing; an encoder quantises the latter).
    """
    if run.reference is None:
        raise AnalysisError(f'{run.path}: no /reference messages: the tracking error needs q_d')
    js, ref = run.joint_states, run.reference
    if run.truth is not None:
        it, ir = align(run.truth, ref)
        if it.size >= 2 and it.size >= align(js, ref)[0].size:
            js, ia, ib = run.truth, it, ir
        else:
            ia, ib = align(js, ref)
    else:
        ia, ib = align(js, ref)
    if ia.size < 2:
        raise AnalysisError(f'{run.path}: /joint_states and /reference share fewer than two '
                            'stamps (the contract stamps step k of both with t_k)')
    return Tracking(js.t_s[ia], js.position[ia], js.velocity[ia], ref.position[ib],
                    ref.velocity[ib], ref.effort[ib])


def observer_track(run: RunData) -> ObserverTrack | None:
    """Estimate and ground truth matched by stamp, or None if either is missing."""
    if run.estimate is None or run.truth is None:
        return None
    ia, ib = align(run.estimate, run.truth)
    if ia.size == 0:
        return None
    return ObserverTrack(run.estimate.t_s[ia], run.estimate.effort[ia], run.truth.effort[ib])


def label(run: RunData) -> str:
    """The controller the data says ran: its name; ``ambiguous (a, b)`` if ``/diagnostics``
    names several laws (a switch during the run, or several runs in one bag: the samples
    cannot be told apart); the bag's name if no controller said."""
    if run.controller:
        return run.controller
    if len(run.controllers) > 1:
        return f'ambiguous ({", ".join(run.controllers)})'
    return run.name


def _period_s(t: FloatArray) -> float:
    d = np.diff(t)
    return float(np.median(d)) if d.size else float('nan')


def _list(x: Any) -> Any:
    """JSON-ready: arrays to lists, NaN/inf to None."""
    if isinstance(x, np.ndarray):
        return [_list(v) for v in x.tolist()]
    if isinstance(x, (list, tuple)):
        return [_list(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def torques(run: RunData, trk: Tracking) -> tuple[FloatArray | None, str]:
    """The torque command series and where it came from."""
    if np.all(np.isfinite(trk.tau)):
        return trk.tau, '/reference effort (tau_k, stamped)'
    if run.commands is not None and len(run.commands) >= 2:
        return run.commands.tau_nm, '/effort_controller/commands (arrival order)'
    return None, 'none recorded'


def timing(run: RunData) -> dict[str, Any]:
    """``/joint_states`` rate and gaps, from the header stamps and from the bag's log times."""
    js = run.joint_states
    out: dict[str, Any] = {'joint_states_rate_source': 'header stamps'}
    if len(js) >= 2 and js.t_s[-1] > js.t_s[0]:
        out['joint_states_rate_hz'] = metrics.sample_rate_hz(js.t_s)
        out['max_gap_ms'] = metrics.max_gap(js.t_s) * 1e3
        out['missing_joint_states'] = metrics.missing_samples(js.t_s)
    else:
        out.update(joint_states_rate_hz=None, max_gap_ms=None, missing_joint_states=None)
    log_s = np.sort(js.log_time_ns - js.log_time_ns.min()) * 1e-9
    if log_s.size >= 2 and log_s[-1] > log_s[0]:
        out['joint_states_log_rate_hz'] = metrics.sample_rate_hz(log_s)
        out['max_log_gap_ms'] = metrics.max_gap(log_s) * 1e3
    else:
        out.update(joint_states_log_rate_hz=None, max_log_gap_ms=None)
    out['log_time_source'] = run.log_time_source
    return out


def analyze_run(
    run: RunData,
    window_s: tuple[float, float | None] = DEFAULT_WINDOW_S,
    tolerance_rad: float = DEFAULT_TOLERANCE_RAD,
) -> dict[str, Any]:
    """The metrics of one bag as a JSON-ready dict (``None`` where a topic was not recorded)."""
    trk = tracking(run)
    t, err = trk.t_s, trk.error
    t0, t1 = window_s
    try:
        rmse = metrics.rmse(t, err, t0, t1)
        max_e = metrics.max_abs_after(t, err, t0, t1)
    except DomainError as exc:
        span = metrics.window_text((t[0], t[-1]))
        raise AnalysisError(f'{run.path}: {exc} (samples span {span})') from exc
    ctl = run.controller
    paper = metrics.PAPER_TABLE3_RMSE_RAD.get(ctl or '')
    out: dict[str, Any] = {
        'bag': str(run.path),
        'name': run.name,
        'label': label(run),
        'controller': ctl,
        'controllers': list(run.controllers),
        'samples': int(t.size),
        'duration_s': float(t[-1] - t[0]),
        'dt_s': _period_s(t),
        'run_window_s': [float(t[0]), float(t[-1])],
        'window_s': metrics.window_bounds(t, t0, t1),
        'rmse_rad': rmse,
        'paper_rmse_rad': list(paper) if paper else None,
        'rmse_ratio': rmse / np.asarray(paper) if paper else None,
        'max_abs_error_rad': max_e,
        'tolerance_rad': tolerance_rad,
        'settling_time_s': metrics.settling_time(t, err, tolerance_rad),
    }
    tau, source = torques(run, trk)
    out['tau_source'] = source
    out['mean_abs_dtau_nm'] = metrics.mean_abs_dtau(tau) if tau is not None else None
    out['max_abs_tau_nm'] = metrics.max_abs(tau) if tau is not None else None

    obs = observer_track(run)
    out['observer_rms_error_unit'] = (
        f'N m (psi_hat - psi over t >= {OBSERVER_WINDOW_START_S:g} s; smoothed: '
        f'{OBSERVER_SMOOTH_S * 1e3:g} ms moving mean of psi_hat)')
    out['observer_window_s'] = None
    if obs is not None and obs.t_s[-1] >= OBSERVER_WINDOW_START_S:
        out['observer_window_s'] = metrics.window_bounds(obs.t_s, OBSERVER_WINDOW_START_S)
        n = max(1, int(round(OBSERVER_SMOOTH_S / _period_s(obs.t_s))))
        out['observer_rms_error'] = metrics.rms_error(obs.t_s, obs.psi_hat, obs.psi,
                                                      OBSERVER_WINDOW_START_S)
        out['observer_rms_error_smoothed'] = metrics.rms_error(
            obs.t_s, obs.psi_hat, obs.psi, OBSERVER_WINDOW_START_S, smooth_n=n)
        out['observer_max_abs_error'] = metrics.max_abs_after(
            obs.t_s, obs.psi_hat - obs.psi, OBSERVER_WINDOW_START_S)
    else:
        out.update(observer_rms_error=None, observer_rms_error_smoothed=None,
                   observer_max_abs_error=None)

    d = run.diagnostics
    steps = d.steps

    def fraction(counts: tuple[int, ...] | None) -> Any:
        if counts is None or not steps:
            return None
        return np.asarray(counts, dtype=float) / steps

    out.update({
        'diagnostics_steps': steps,
        'guard_active_fraction': fraction(d.guard_active_steps),
        'saturated_fraction': fraction(d.saturated_steps),
        'non_finite_steps': d.non_finite_steps,
        'rejected_commands': d.rejected_commands,
        'timeouts': d.timeouts,
        'plant_mode': d.mode,
    })
    out.update(timing(run))
    out['loop'] = loop_timing(run)
    out['message_counts'] = dict(run.message_counts)
    out['integrity_problems'] = integrity.problems(run)
    out['warnings'] = list(run.warnings)
    return {k: _list(v) for k, v in out.items()}


def _fmt(v: Any, fmt: str = '{:.3e}') -> str:
    return '-' if v is None else fmt.format(v)


LABEL_WIDTH = 52
"""Width of the label column of the per-joint printouts (offline and analyze)."""

WINDOWS_NOTE = ('windows: the error over [2 s, end] as the paper\'s Table 3 (the transient '
                'left out); chattering (mean |tau_k - tau_(k-1)|, N m per step) and the largest '
                'torque over the whole run, as Fig 10 shows it; the observer from 1 s '
                '(its own transient left out)')
"""What the printouts' and the comparison report's three windows are and why."""


def note_lines() -> list[str]:
    """:data:`WINDOWS_NOTE`, wrapped and indented as the printouts' lines."""
    return textwrap.wrap(WINDOWS_NOTE, 100, initial_indent='  ', subsequent_indent='    ')


def joint_rows(rows: Sequence[tuple[str, Any, str]]) -> list[str]:
    """Per-joint printout lines under a ``joint1 joint2 joint3`` header: ``(label, three
    values or None, format)``; a missing value is ``-`` (not recorded). The labels name their
    window and unit the same way in ``fara offline`` and ``fara analyze``."""
    lines = [f"  {'':<{LABEL_WIDTH}}{'joint1':>12}{'joint2':>12}{'joint3':>12}"]
    for label_, values, fmt in rows:
        cells = [None] * 3 if values is None else list(values)
        lines.append(f'  {label_:<{LABEL_WIDTH}}' + ''.join(
            f'{"-":>12}' if v is None else format(v, f'>12{fmt}') for v in cells))
    return lines


def metric_rows(s: dict[str, Any], window: str, run_window: str,
                observer_window: str) -> list[tuple[str, Any, str]]:
    """The rows both printouts share, from keys both summaries have."""
    paper = s.get('paper_rmse_rad')
    ratio = None if not paper else [None if a is None else a / b
                                    for a, b in zip(s['rmse_rad'], paper)]
    return [
        (f'RMSE eq 31 over {window} (rad)', s['rmse_rad'], '.3e'),
        (f"paper's Table 3, over {metrics.PAPER_WINDOW_TEXT} (rad)", paper, '.3e'),
        ('ours / paper', ratio, '.3g'),
        (f'max |e| over {window} (rad)', s['max_abs_error_rad'], '.3e'),
        (f'chattering over {run_window} (N m per step)', s['mean_abs_dtau_nm'], '.3e'),
        (f'max |tau| over {run_window} (N m)', s['max_abs_tau_nm'], '.3e'),
        (f'observer RMS error over {observer_window} (N m)', s['observer_rms_error'], '.3e'),
        ('  same, 10 ms mean of the estimate (N m)', s['observer_rms_error_smoothed'], '.3e'),
        ('guard active (fraction of steps)', s['guard_active_fraction'], '.4f'),
        ('saturated (fraction of steps)', s['saturated_fraction'], '.4f'),
    ]


def format_summary(s: dict[str, Any]) -> str:
    """Readable multi-line summary of :func:`analyze_run`'s result."""
    window = metrics.window_text(s['window_s'])
    run_window = metrics.window_text(s['run_window_s'])
    obs = s.get('observer_window_s')
    rows = metric_rows(s, window, run_window, metrics.window_text(obs) if obs else '-')
    rows.insert(4, (f"settling to |e| <= {s['tolerance_rad']:g} rad (s)", s['settling_time_s'],
                    '.3f'))
    named = s['label'] if s['label'] == s['name'] else f"{s['label']}, bag {s['name']}"
    lines = [
        f"{named}: {s['samples']} samples over {run_window} ({s['bag']})",
        *joint_rows(rows),
        f"  /joint_states: {_fmt(s['joint_states_rate_hz'], '{:.1f}')} Hz by header stamps, "
        f"largest gap {_fmt(s['max_gap_ms'], '{:.3g}')} ms, "
        f"{_fmt(s['missing_joint_states'], '{:d}')} missing; by log times "
        f"({s['log_time_source']}) {_fmt(s['joint_states_log_rate_hz'], '{:.1f}')} Hz, "
        f"largest gap {_fmt(s['max_log_gap_ms'], '{:.3g}')} ms",
    ]
    if s.get('loop'):
        lines.append(format_loop_timing(s['loop'], s.get('plant_mode')))
    for problem in s.get('integrity_problems') or ():
        lines.append(f'  FLAGGED (not one complete run of one system): {problem}')
    if s['non_finite_steps'] or s['rejected_commands'] or s['timeouts']:
        lines.append(f"  non-finite steps {s['non_finite_steps']}, rejected commands "
                     f"{s['rejected_commands']}, timeouts {s['timeouts']}")
    return '\n'.join(lines)


def _window_note(summaries: Sequence[dict[str, Any]]) -> str:
    windows = sorted({tuple(s['window_s']) for s in summaries})
    ours = '; '.join(metrics.window_text(w) for w in windows)
    if ours == metrics.PAPER_WINDOW_TEXT:
        return f'RMSE of eq 31 over {ours}, the window of Table 3 of the paper.'
    return (f'RMSE of eq 31 over {ours} (ours); Table 3 of the paper: over '
            f'{metrics.PAPER_WINDOW_TEXT}.')


def table3_markdown(summaries: Sequence[dict[str, Any]]) -> str:
    """Table 3 of the paper beside ours, one row per bag (Markdown). The first column is the
    controller the data says ran (:func:`label`); a ``bag`` column is added when a bag's name
    says something else."""
    with_bag = any(s['name'] != s['label'] for s in summaries)
    head = (['bag'] if with_bag else []) + ['controller']
    for j in (1, 2, 3):
        head += [f'E{j} (rad)', f'paper E{j} (rad)', 'ours / paper']
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head[:-9]) + '---:|' * 9]
    for s in summaries:
        cells = ([s['name']] if with_bag else []) + [s['label']]
        paper = s['paper_rmse_rad'] or [None] * 3
        ratio = s['rmse_ratio'] or [None] * 3
        for j in range(3):
            cells += [_fmt(s['rmse_rad'][j]), _fmt(paper[j]), _fmt(ratio[j], '{:.3g}')]
        lines.append('| ' + ' | '.join(cells) + ' |')
    lines += ['', _window_note(summaries)]
    return '\n'.join(lines)


def table3_beside_markdown(realtime: Sequence[dict[str, Any]],
                           lockstep: dict[str, list[float] | None]) -> str:
    """Table 3 of realtime runs beside the lockstep figures of the same laws (``lockstep``:
    controller -> RMSE per joint; the offline loop, which a lockstep run reproduces to the
    last digit) and the paper (Markdown)."""
    head = ['controller']
    for j in (1, 2, 3):
        head += [f'realtime E{j} (rad)', f'lockstep E{j} (rad)', 'realtime / lockstep']
    head += ['paper E1, E2, E3 (rad)']
    lines = ['| ' + ' | '.join(head) + ' |', '|---|' + '---:|' * 10]
    for s in realtime:
        lock = lockstep.get(s['controller'] or '') or [None] * 3
        cells = [s['label']]
        for j in range(3):
            rt, ls = s['rmse_rad'][j], lock[j]
            ratio = rt / ls if rt is not None and ls else None
            cells += [_fmt(rt), _fmt(ls), _fmt(ratio, '{:.3g}')]
        paper = s['paper_rmse_rad']
        cells.append(', '.join(_fmt(v, '{:.3g}') for v in paper) if paper else '-')
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def loop_timing_markdown(summaries: Sequence[dict[str, Any]]) -> str:
    """The loop figures of :mod:`fara_analysis.loop_timing`, one row per bag."""
    lines = ['| controller | states acted on | latency p50 / p99 / max (ms) | largest stall (ms) '
             '| plant fell behind: times, simulated s given up, max late (ms) |',
             '|---|---|---|---|---|']
    for s in summaries:
        t = s['loop']
        acted = _fmt(t['acted_on_fraction'] and 100 * t['acted_on_fraction'], '{:.2f} %')
        lines.append(
            f"| {s['label']} | {acted} of {t['states']} "
            f"| {_fmt(t['latency_ms_p50'], '{:.3f}')} / {_fmt(t['latency_ms_p99'], '{:.3f}')} / "
            f"{_fmt(t['latency_ms_max'], '{:.3f}')} | {_fmt(t['largest_stall_ms'], '{:.3g}')} "
            f"| {fell_behind_text(t, s.get('plant_mode'))} |")
    return '\n'.join(lines)
