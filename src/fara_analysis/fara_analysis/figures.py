"""Figs 4-10 of the paper from recorded bags (matplotlib, Agg, PNG), one bag per controller.

* Fig 4: observer estimate psi_hat against the plant's ground truth psi per joint, and the
  error (raw and 10 ms mean, log scale); one figure per bag that recorded both.
* Fig 5: end-effector path, desired and actual, in 3D (forward kinematics of
  :class:`fara_common.model.RobotModel`, subsampled), and the Cartesian error over time.
* Fig 6: joint positions of every controller and the reference, whole run and the first
  second (the reaching phase, where they differ).
* Figs 7-9: tracking error of joint 1, 2, 3 for every controller; lower panel ``|e|`` on a log
  scale over the RMSE window, with each law's RMSE.
* Fig 10: control torques, one column per controller (small multiples: chattering bands of
  similar width would hide each other), and a 50 ms zoom with every law.

Every law stays visible where several are drawn: its own colour and line style, the laws with
the larger errors drawn first, the reference or desired path as a wide light band underneath.
Log axes start where the data is meaningful (the 1 % quantile of the values drawn, on a decade),
not at an exact zero. Legends sit below the panels, off the data. Each figure comes with a
caption (:class:`Drawn`) that says what is drawn, which the report prints under it.

Figures are made with :class:`matplotlib.figure.Figure` (no pyplot state, no GUI backend) and
written whole or not at all (:func:`fara_common.cli.files.write_atomically`). The colours, line
styles and drawing helpers are in :mod:`fara_analysis.figure_style`.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from fara_analysis import metrics
from fara_analysis.bag import RunData
from fara_analysis.errors import AnalysisError
from fara_analysis.figure_style import (
    REFERENCE,
    DrawnRun,
    envelope_of,
    largest_first,
    line_widths,
    log_ylim,
    new_figure,
    place_legend,
    positive_only,
    prepare_runs,
    run_names,
    save_figure,
    window_of,
    zoom_start,
)
from fara_analysis.report import DEFAULT_WINDOW_S, OBSERVER_SMOOTH_S, observer_track
from fara_common import JOINT_NAMES
from fara_common.mathutil import FloatArray

FK_POINTS = 2000
"""End-effector samples per path in Fig 5 (forward kinematics is per sample)."""
REACHING_S = 1.0
"""Length of the reaching-phase panels of Fig 6 (s)."""


class Drawn(NamedTuple):
    """A figure written by :func:`make_figures` and its caption."""

    path: Path
    caption: str


# --- the figures --------------------------------------------------------------------------
def fig4_observer(r: DrawnRun, path: Path) -> Drawn | None:
    """Fig 4 for one bag, or None if it lacks the estimate or the truth."""
    obs = observer_track(r.run)
    if obs is None or obs.t_s.size < 2:
        return None
    t = obs.t_s
    n = max(1, int(round(OBSERVER_SMOOTH_S / float(np.median(np.diff(t))))))
    err = positive_only(obs.psi_hat - obs.psi)
    err_s = positive_only(metrics.moving_average(obs.psi_hat, n) - obs.psi)
    fig = new_figure(12, 8.5)
    axes = fig.subplots(3, 2, sharex=True)
    for j, name in enumerate(JOINT_NAMES):
        a, b = axes[j]
        a.plot(*envelope_of(t, obs.psi_hat[:, j]), color=r.colour, lw=0.6,
               label=r'estimate $\hat\psi$')
        # the truth on top, thin: the estimate's chatter band would hide a line under it
        a.plot(*envelope_of(t, obs.psi[:, j]), color='k', lw=0.9, ls='--',
               label=r'ground truth $\psi$')
        a.set_ylabel(rf'{name}: $\psi$ (N m)')
        a.grid(alpha=0.3)
        b.semilogy(*envelope_of(t, err[:, j]), color=r.colour, lw=0.5, alpha=0.35,
                   label=r'$|\hat\psi - \psi|$, raw')
        b.semilogy(*envelope_of(t, err_s[:, j]), color='k', lw=0.8,
                   label=rf'$|\hat\psi - \psi|$, {OBSERVER_SMOOTH_S * 1e3:g} ms mean of '
                   r'$\hat\psi$')
        log_ylim(b, [err[:, j], err_s[:, j]])
        b.set_ylabel(r'$|\hat\psi - \psi|$ (N m)')
        b.grid(alpha=0.3, which='both')
    axes[0][0].set_title('lumped uncertainty: estimate and ground truth')
    axes[0][1].set_title('estimation error (log scale)')
    axes[-1][0].set_xlabel('time (s)')
    axes[-1][1].set_xlabel('time (s)')
    fig.suptitle(f'Fig 4: USOSMDO estimate of the lumped uncertainty, {r.name} run')
    place_legend(fig)
    caption = (f'Fig 4 ({r.name} run): the observer\'s estimate psi_hat = -M_c y3_hat '
               '(/disturbance_estimate) against the lumped uncertainty psi the plant applied '
               '(/disturbance_truth, black dashed, drawn over the estimate\'s chatter band), both '
               'in N m; right: the error, raw (light) and '
               f'with the estimate averaged over {OBSERVER_SMOOTH_S * 1e3:g} ms (black), on a '
               'log axis from the 1 % quantile of the error. The sign term of eq 9 makes the '
               'raw estimate chatter by about xi2 h / 2 per step.')
    return Drawn(save_figure(fig, path), caption)


def _length(mm: float) -> str:
    """``0.18 mm``, ``0.21 um`` (below 0.01 mm)."""
    if not math.isfinite(mm):
        return '? mm'
    return f'{mm:.2g} mm' if mm >= 0.01 else f'{mm * 1e3:.2g} um'


def _tool_path(q: FloatArray, model) -> tuple[np.ndarray, FloatArray]:  # noqa: ANN001
    """Sample indices (at most FK_POINTS, evenly spread) and the tool positions there (m)."""
    idx = np.unique(np.linspace(0, q.shape[0] - 1, min(FK_POINTS, q.shape[0])).astype(int))
    return idx, np.array([model.tool_position(np.ascontiguousarray(q[i])) for i in idx])


def fig5_end_effector(runs: Sequence[DrawnRun], path: Path,
                      window_s: tuple[float, float | None]) -> Drawn:
    """Fig 5: tool path in 3D, the desired one and one run per panel (the actual paths lie
    within a fraction of a millimetre of each other, so drawn together only the last would
    show), and the Cartesian error of every run."""
    from fara_common.model import RobotModel

    model = RobotModel()
    n = len(runs)
    fig = new_figure(max(13.0, 4.4 * n), 10.5)
    grid = fig.add_gridspec(2, n, height_ratios=[1.25, 1])
    ax_e = fig.add_subplot(grid[1, :])
    errors, worst = [], []
    for c, r in enumerate(runs):
        ax3 = fig.add_subplot(grid[0, c], projection='3d')
        i, p = _tool_path(r.trk.q, model)
        _, p_d = _tool_path(r.trk.q_d, model)
        ax3.plot(p_d[:, 0], p_d[:, 1], p_d[:, 2], **{**REFERENCE, 'lw': 7.0},
                 label='desired path')
        ax3.scatter(*p_d[0], color='0.3', marker='x', s=40, label='desired start')
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], **r.line(lw=1.2))
        ax3.scatter(*p[0], color=r.colour, s=18, label='actual start')
        ax3.set_xlabel('x (m)', fontsize=8)
        ax3.set_ylabel('y (m)', fontsize=8)
        ax3.set_zlabel('z (m)', fontsize=8, labelpad=-2)
        ax3.tick_params(labelsize=7)
        e = positive_only(np.linalg.norm(p - p_d, axis=1) * 1e3)
        errors.append((r, r.trk.t_s[i], e))
        m = r.trk.t_s[i] >= window_s[0]
        worst.append(float(np.nanmax(e[m])) if m.any() else math.nan)
        ax3.set_title(f'{r.name}: within {_length(worst[-1])} of the desired path\n'
                      f'from {window_s[0]:g} s', fontsize=10)
    for r in largest_first(runs, None, window_s):
        _, t_i, e = next(x for x in errors if x[0] is r)
        ax_e.semilogy(t_i, e, **r.line(lw=1.0))
    log_ylim(ax_e, [x[2] for x in errors])
    ax_e.set_xlabel('time (s)')
    ax_e.set_ylabel(r'$\|p - p_d\|$ (mm)')
    ax_e.set_title(f'Cartesian tracking error of the tool point (log scale, {FK_POINTS} '
                   'samples per run)', fontsize=10)
    ax_e.grid(alpha=0.3, which='both')
    fig.suptitle(f'Fig 5: end-effector trajectory, desired and actual ({run_names(runs)})')
    place_legend(fig)
    caption = ('Fig 5: top, the tool point (forward kinematics of the URDF) of the desired path '
               '(wide grey band; x: its start) and of one run per panel (dot: its start, 0.1 rad '
               'per joint away); the runs join the desired path within the first second and '
               'then lie on the band at this scale. Bottom: the distance between the actual and '
               'the desired tool point in mm, on a log axis from the 1 % quantile of the '
               'values drawn.')
    return Drawn(save_figure(fig, path), caption)


def fig6_positions(runs: Sequence[DrawnRun], path: Path) -> Drawn:
    """Fig 6: joint positions of every controller and the reference; right: the first
    :data:`REACHING_S` s, where they differ."""
    fig = new_figure(13, 8.5)
    axes = fig.subplots(3, 2, gridspec_kw={'width_ratios': [2.2, 1]})
    ref = runs[0].trk
    for j, name in enumerate(JOINT_NAMES):
        full, early = axes[j]
        full.plot(*envelope_of(ref.t_s, ref.q_d[:, j]), **REFERENCE, label=r'reference $q_d$')
        m = ref.t_s <= ref.t_s[0] + REACHING_S
        early.plot(ref.t_s[m], ref.q_d[m, j], **REFERENCE)
        for r, width in zip(runs, line_widths(len(runs)), strict=True):
            # nested widths: lines that coincide at this scale all stay visible
            full.plot(*envelope_of(r.trk.t_s, r.trk.q[:, j]), **r.line(lw=width))
            m = r.trk.t_s <= r.trk.t_s[0] + REACHING_S
            early.plot(r.trk.t_s[m], r.trk.q[m, j], **r.line(lw=1.2))
        full.set_ylabel(f'{name} (rad)')
        full.grid(alpha=0.3)
        early.grid(alpha=0.3)
    axes[0][0].set_title('whole run')
    axes[0][1].set_title(f'first {REACHING_S:g} s (reaching phase)')
    axes[-1][0].set_xlabel('time (s)')
    axes[-1][1].set_xlabel('time (s)')
    fig.suptitle(f'Fig 6: joint positions of {run_names(runs)} and the reference')
    place_legend(fig)
    caption = ('Fig 6: joint positions q (rad) of each run over the reference q_d of eq 28 '
               '(wide grey band), each run drawn thinner than the one before so that lines that '
               'coincide stay visible. After the reaching phase every run lies on the reference '
               'at this scale (the tracking errors are in Figs 7-9); the right column shows the '
               f'first {REACHING_S:g} s, where the laws differ.')
    return Drawn(save_figure(fig, path), caption)


def fig_tracking_error(runs: Sequence[DrawnRun], joint: int, path: Path, number: int,
                       window_s: tuple[float, float | None]) -> Drawn:
    """Figs 7-9: tracking error of one joint; lower panel |e| on a log scale over the RMSE
    window, with each law's RMSE (eq 31)."""
    w0, w1 = window_of(runs[0].trk, window_s)
    win = metrics.window_text((w0, w1))
    fig = new_figure(11, 7.8)
    top, low = fig.subplots(2, 1)
    name = JOINT_NAMES[joint]
    top.axvspan(w0, w1, color='0.92', zorder=0, label=f'RMSE window {win} (eq 31)')
    drawn = []
    for r in largest_first(runs, joint, window_s):
        t, e = r.trk.t_s, r.trk.error[:, joint]
        top.plot(*envelope_of(t, e), **r.line(lw=0.9))
        m = (t >= w0) & (t <= w1)
        if m.any():
            a = positive_only(e[m])
            low.semilogy(*envelope_of(t[m], a), **r.line(lw=0.6, ls='-'))
            drawn.append(a)
            rmse = float(np.sqrt(np.mean(e[m] ** 2)))
            low.axhline(rmse, color=r.colour, ls=':', lw=1.4)
    if drawn:
        low.plot([], [], color='k', ls=':', lw=1.4, label='RMSE of each law (eq 31)')
    log_ylim(low, drawn)
    top.set_ylabel(f'$e$ {name} (rad)')
    top.set_xlabel('time (s)')
    top.set_title(f'tracking error $e = q - q_d$, {name}, whole run')
    top.grid(alpha=0.3)
    low.set_ylabel(f'$|e|$ {name} (rad)')
    low.set_xlabel('time (s)')
    low.set_title(f'$|e|$ over the RMSE window {win} (log scale); dotted: RMSE')
    low.grid(alpha=0.3, which='both')
    fig.suptitle(f'Fig {number}: tracking error of {name}, {run_names(runs)}')
    place_legend(fig)
    caption = (f'Fig {number}: tracking error e = q - q_d of {name} (rad). Top: the whole run; '
               f'the grey band is the window of the RMSE, {win}. Bottom: |e| in that window on '
               'a log axis from the 1 % quantile of the values drawn (the dips are zero '
               'crossings); dotted lines: each law\'s RMSE (eq 31), the numbers of Table 3. The '
               'law with the largest error is drawn first.')
    return Drawn(save_figure(fig, path), caption)


def fig10_torques(runs: Sequence[DrawnRun], path: Path, window_s: tuple[float, float | None],
                  zoom_s: float = 0.05) -> Drawn:
    """Fig 10: control torques; one whole-run column per controller and a ``zoom_s`` window
    in steady state with every controller."""
    n = len(runs)
    fig = new_figure(4.2 * n + 4.6, 8.5)
    axes = fig.subplots(3, n + 1, squeeze=False, gridspec_kw={'width_ratios': [1] * n + [1.3]})
    t_ref = runs[0].trk.t_s
    z0 = zoom_start(t_ref, window_s[0], zoom_s)
    zoom_order = largest_first(runs, None, window_s)
    for j, name in enumerate(JOINT_NAMES):
        lo, hi = np.inf, -np.inf
        zoom = axes[j][n]
        for c, r in enumerate(runs):
            full = axes[j][c]
            t, tau = r.trk.t_s, r.trk.tau[:, j]
            if not np.isfinite(tau).any():
                full.text(0.5, 0.5, 'no torque recorded', ha='center', transform=full.transAxes)
                continue
            full.plot(*envelope_of(t, tau), color=r.colour, lw=0.6, label=r.name)
            full.axvspan(z0, z0 + zoom_s, color='0.35', alpha=0.8, zorder=0, lw=0)
            steady = tau[t >= window_s[0]]
            if steady.size:
                lo, hi = min(lo, float(np.nanmin(steady))), max(hi, float(np.nanmax(steady)))
            full.grid(alpha=0.3)
            if j == 0:
                full.set_title(f'{r.name}, whole run\n(y range of t >= {window_s[0]:g} s; '
                               'dark grey: zoom)', fontsize=10)
        for r in zoom_order:
            t, tau = r.trk.t_s, r.trk.tau[:, j]
            m = (t >= z0) & (t <= z0 + zoom_s)
            if m.any() and np.isfinite(tau[m]).any():
                zoom.step(t[m], tau[m], where='post',
                          **r.line(lw=1.6 if r.style == '-' else 1.1))
        if hi > lo:  # the steady state's range, shared by the row: comparable bands
            pad = 0.08 * (hi - lo)
            for c in range(n):
                axes[j][c].set_ylim(lo - pad, hi + pad)
        axes[j][0].set_ylabel(rf'$\tau$ {name} (N m)')
        zoom.grid(alpha=0.3)
    axes[0][n].set_title(f'zoom: {zoom_s * 1e3:g} ms from {z0:g} s (held per step)')
    for c in range(n + 1):
        axes[-1][c].set_xlabel('time (s)')
    subject = f'of {run_names(runs)}' if n > 1 else f'of the {runs[0].name} run'
    fig.suptitle(f'Fig 10: control torque {subject}')
    place_legend(fig)
    caption = (f'Fig 10: the torque command tau_k (N m) of each run, one column per law so '
               'that one chattering band does not hide another; each row shares its y range, '
               f'that of t >= {window_s[0]:g} s (the start-up transient is cut off). The dark '
               f'grey strip marks the {zoom_s * 1e3:g} ms shown in the right column with every '
               'law, held over each 1 ms step as the plant applies it.')
    return Drawn(save_figure(fig, path), caption)


def make_figures(
    runs: Sequence[RunData],
    out_dir: str | Path,
    window_s: tuple[float, float | None] = DEFAULT_WINDOW_S,
    zoom_s: float = 0.05,
) -> list[Drawn]:
    """Write Figs 4-10 for ``runs`` (one per controller) into ``out_dir``."""
    if not runs:
        raise AnalysisError('no bag to plot')
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AnalysisError(f'cannot create the plot directory {out}: {exc.strerror}') from exc
    drawn = prepare_runs(runs)
    figures: list[Drawn] = []
    for r in drawn:
        safe = ''.join(c if c.isalnum() or c in '-_' else '_' for c in r.name)
        d = fig4_observer(r, out / f'fig4_observer_{safe}.png')
        if d is not None:
            figures.append(d)
    figures.append(fig5_end_effector(drawn, out / 'fig5_end_effector_path.png', window_s))
    figures.append(fig6_positions(drawn, out / 'fig6_joint_positions.png'))
    for j in range(len(JOINT_NAMES)):
        name = f'fig{7 + j}_tracking_error_joint{j + 1}.png'
        figures.append(fig_tracking_error(drawn, j, out / name, 7 + j, window_s))
    figures.append(fig10_torques(drawn, out / 'fig10_control_torques.png', window_s, zoom_s))
    return figures
