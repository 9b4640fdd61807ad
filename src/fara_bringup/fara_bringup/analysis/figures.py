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
written whole or not at all (:func:`fara_bringup.files.write_atomically`).
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from fara_bringup.analysis import metrics
from fara_bringup.analysis.bag import RunData
from fara_bringup.analysis.report import (
    DEFAULT_WINDOW_S,
    OBSERVER_SMOOTH_S,
    Tracking,
    label,
    observer_track,
    tracking,
)
from fara_bringup.errors import AnalysisError
from fara_common import JOINT_NAMES
from fara_common.mathutil import FloatArray

COLOURS = {'smc': 'tab:red', 'nftsmc': 'tab:blue', 'proposed': 'tab:green', 'ctc': 'tab:purple'}
STYLES = {'smc': '-', 'nftsmc': '--', 'proposed': '-', 'ctc': '-.'}
"""Line style of each law: the two sliding-mode baselines, which chatter alike, differ in
style as well as colour."""
OTHER_COLOURS = ('tab:purple', 'tab:orange', 'tab:brown', 'tab:pink', 'tab:olive', 'tab:cyan')
OTHER_STYLES = ('-.', ':', '-', '--')
REFERENCE = {'color': '0.55', 'lw': 5.0, 'alpha': 0.45, 'solid_capstyle': 'butt'}
"""The reference / desired path: a wide light band under the actual lines."""
DPI = 110
FK_POINTS = 2000
"""End-effector samples per path in Fig 5 (forward kinematics is per sample)."""
ENVELOPE_BINS = 1500
"""Bins of the min/max envelope a long series is drawn with (see :func:`_envelope`)."""
LOG_QUANTILE = 0.01
"""A log axis starts at this quantile of the positive values drawn (rounded down to a decade):
a zero crossing of the error (or its exact zero at t = 0) would otherwise stretch it to
1e-12."""
REACHING_S = 1.0
"""Length of the reaching-phase panels of Fig 6 (s)."""


class Drawn(NamedTuple):
    """A figure written by :func:`make_figures` and its caption."""

    path: Path
    caption: str


def _figure(w: float, h: float):  # noqa: ANN202 - matplotlib Figure
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=DPI, layout='constrained')


def _save(fig, path: Path) -> Path:  # noqa: ANN001
    """Write the PNG whole or not at all (a full disk leaves no truncated file)."""
    from fara_bringup.files import write_atomically

    return write_atomically(path, lambda f: fig.savefig(f, format='png'))


def _legend(fig, ncol: int | None = None) -> None:  # noqa: ANN001
    """One legend for the whole figure, below the panels (off the data)."""
    seen: dict[str, object] = {}
    for ax in fig.axes:
        for handle, text in zip(*ax.get_legend_handles_labels()):
            if not text.startswith('_'):
                seen.setdefault(text, handle)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc='outside lower center',
                   ncol=ncol or len(seen), frameon=False, fontsize=9)


class _Run:
    """One bag as drawn: label, colour, line style, aligned tracking samples."""

    def __init__(self, run: RunData, name: str, colour: str, style: str) -> None:
        self.run = run
        self.name = name
        self.colour = colour
        self.style = style
        self.trk: Tracking = tracking(run)

    def line(self, **kw: object) -> dict[str, object]:
        return {'color': self.colour, 'ls': self.style, 'label': self.name, **kw}


def _prepare(runs: Sequence[RunData]) -> list[_Run]:
    labels = [label(r) for r in runs]
    out = []
    spare = iter(OTHER_COLOURS * 4)
    spare_style = iter(OTHER_STYLES * 8)
    for r, lab in zip(runs, labels, strict=False):
        unique = labels.count(lab) == 1
        name = lab if unique else f'{lab} ({r.name})'
        colour = COLOURS.get(lab) if unique else None
        style = STYLES.get(lab) if unique else None
        out.append(_Run(r, name, colour or next(spare), style or next(spare_style)))
    return out


def _widths(n: int) -> list[float]:
    """Line widths from wide (drawn first) to thin (drawn last)."""
    return [2.8] if n == 1 else list(np.linspace(2.8, 0.9, n))


def _names(runs: Sequence[_Run]) -> str:
    """``smc``, ``smc and proposed``, ``smc, nftsmc and proposed``."""
    names = [r.name for r in runs]
    return names[0] if len(names) == 1 else ', '.join(names[:-1]) + ' and ' + names[-1]


def _largest_first(runs: Sequence[_Run], joint: int | None,
                   window_s: tuple[float, float | None]) -> list[_Run]:
    """The runs by decreasing RMSE over the window (of ``joint``, or of the worst joint), so
    the smaller errors are drawn on top of the larger ones."""
    def size(r: _Run) -> float:
        try:
            e = metrics.rmse(r.trk.t_s, r.trk.error, window_s[0], window_s[1])
        except Exception:  # noqa: BLE001 - no sample in the window: draw it first
            return math.inf
        v = float(e[joint] if joint is not None else np.max(e))
        return v if math.isfinite(v) else math.inf

    return sorted(runs, key=size, reverse=True)


def _positive(x: FloatArray) -> FloatArray:
    """``|x|`` with exact zeros as NaN (a log axis has no place for them)."""
    a = np.abs(np.asarray(x, dtype=float))
    return np.where(a > 0, a, np.nan)


def _log_ylim(ax, values: Sequence[FloatArray]) -> None:  # noqa: ANN001
    """The y range of a log axis from the data drawn: from the :data:`LOG_QUANTILE` quantile
    of the positive values (down to its decade) to their maximum (up to its decade)."""
    pos = np.concatenate([np.ravel(v) for v in values]) if values else np.array([])
    pos = pos[np.isfinite(pos) & (pos > 0)]
    if pos.size == 0:
        return
    lo = 10.0 ** math.floor(math.log10(float(np.quantile(pos, LOG_QUANTILE))))
    hi = 10.0 ** math.ceil(math.log10(float(pos.max())))
    ax.set_ylim(lo, hi if hi > lo else lo * 10)


def _envelope(t: FloatArray, y: FloatArray,
              bins: int = ENVELOPE_BINS) -> tuple[FloatArray, FloatArray]:
    """``(t, y)`` reduced to the min and max of ``y`` in each of ``bins`` equal index bins:
    drawn as a line it covers the same pixels as the full series (a 30 s run has 30 000
    samples, a panel ~1500 pixels), at a fraction of the drawing time. NaN samples are
    ignored within a bin."""
    n = t.size
    if n <= 4 * bins:
        return t, y
    per = n // bins
    m = per * bins
    yb = y[:m].reshape(bins, per)
    filled = np.isfinite(yb).any(axis=1)
    safe = np.where(np.isfinite(yb), yb, np.nan)
    i_min = np.where(filled, np.nanargmin(np.where(filled[:, None], safe, 0.0), axis=1), 0)
    i_max = np.where(filled, np.nanargmax(np.where(filled[:, None], safe, 0.0), axis=1), 0)
    base = np.arange(bins) * per
    idx = np.sort(np.concatenate([i_min + base, i_max + base, np.arange(m, n)]))
    return t[idx], y[idx]


def _zoom_start(t: FloatArray, t0: float, width: float) -> float:
    """Start of the zoom window: the middle of the steady-state window, on a 10 ms grid."""
    mid = 0.5 * (max(t0, float(t[0])) + float(t[-1]))
    start = min(mid, float(t[-1]) - width)
    return max(float(t[0]), round(start, 2))


def _window(trk: Tracking, window_s: tuple[float, float | None]) -> tuple[float, float]:
    t1 = float(trk.t_s[-1]) if window_s[1] is None else min(window_s[1], float(trk.t_s[-1]))
    return window_s[0], t1


# --- the figures --------------------------------------------------------------------------
def fig4_observer(r: _Run, path: Path) -> Drawn | None:
    """Fig 4 for one bag, or None if it lacks the estimate or the truth."""
    obs = observer_track(r.run)
    if obs is None or obs.t_s.size < 2:
        return None
    t = obs.t_s
    n = max(1, int(round(OBSERVER_SMOOTH_S / float(np.median(np.diff(t))))))
    err = _positive(obs.psi_hat - obs.psi)
    err_s = _positive(metrics.moving_average(obs.psi_hat, n) - obs.psi)
    fig = _figure(12, 8.5)
    axes = fig.subplots(3, 2, sharex=True)
    for j, name in enumerate(JOINT_NAMES):
        a, b = axes[j]
        a.plot(*_envelope(t, obs.psi_hat[:, j]), color=r.colour, lw=0.6,
               label=r'estimate $\hat\psi$')
        # the truth on top, thin: the estimate's chatter band would hide a line under it
        a.plot(*_envelope(t, obs.psi[:, j]), color='k', lw=0.9, ls='--',
               label=r'ground truth $\psi$')
        a.set_ylabel(rf'{name}: $\psi$ (N m)')
        a.grid(alpha=0.3)
        b.semilogy(*_envelope(t, err[:, j]), color=r.colour, lw=0.5, alpha=0.35,
                   label=r'$|\hat\psi - \psi|$, raw')
        b.semilogy(*_envelope(t, err_s[:, j]), color='k', lw=0.8,
                   label=rf'$|\hat\psi - \psi|$, {OBSERVER_SMOOTH_S * 1e3:g} ms mean of '
                   r'$\hat\psi$')
        _log_ylim(b, [err[:, j], err_s[:, j]])
        b.set_ylabel(r'$|\hat\psi - \psi|$ (N m)')
        b.grid(alpha=0.3, which='both')
    axes[0][0].set_title('lumped uncertainty: estimate and ground truth')
    axes[0][1].set_title('estimation error (log scale)')
    axes[-1][0].set_xlabel('time (s)')
    axes[-1][1].set_xlabel('time (s)')
    fig.suptitle(f'Fig 4: USOSMDO estimate of the lumped uncertainty, {r.name} run')
    _legend(fig)
    caption = (f'Fig 4 ({r.name} run): the observer\'s estimate psi_hat = -M_c y3_hat '
               '(/disturbance_estimate) against the lumped uncertainty psi the plant applied '
               '(/disturbance_truth, black dashed, drawn over the estimate\'s chatter band), both '
               'in N m; right: the error, raw (light) and '
               f'with the estimate averaged over {OBSERVER_SMOOTH_S * 1e3:g} ms (black), on a '
               'log axis from the 1 % quantile of the error. The sign term of eq 9 makes the '
               'raw estimate chatter by about xi2 h / 2 per step.')
    return Drawn(_save(fig, path), caption)


def _length(mm: float) -> str:
    """``0.18 mm``, ``0.21 um`` (below 0.01 mm)."""
    if not math.isfinite(mm):
        return '? mm'
    return f'{mm:.2g} mm' if mm >= 0.01 else f'{mm * 1e3:.2g} um'


def _tool_path(q: FloatArray, model) -> tuple[np.ndarray, FloatArray]:  # noqa: ANN001
    """Sample indices (at most FK_POINTS, evenly spread) and the tool positions there (m)."""
    idx = np.unique(np.linspace(0, q.shape[0] - 1, min(FK_POINTS, q.shape[0])).astype(int))
    return idx, np.array([model.tool_position(np.ascontiguousarray(q[i])) for i in idx])


def fig5_end_effector(runs: Sequence[_Run], path: Path,
                      window_s: tuple[float, float | None]) -> Drawn:
    """Fig 5: tool path in 3D, the desired one and one run per panel (the actual paths lie
    within a fraction of a millimetre of each other, so drawn together only the last would
    show), and the Cartesian error of every run."""
    from fara_common.model import RobotModel

    model = RobotModel()
    n = len(runs)
    fig = _figure(max(13.0, 4.4 * n), 10.5)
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
        e = _positive(np.linalg.norm(p - p_d, axis=1) * 1e3)
        errors.append((r, r.trk.t_s[i], e))
        m = r.trk.t_s[i] >= window_s[0]
        worst.append(float(np.nanmax(e[m])) if m.any() else math.nan)
        ax3.set_title(f'{r.name}: within {_length(worst[-1])} of the desired path\n'
                      f'from {window_s[0]:g} s', fontsize=10)
    for r in _largest_first(runs, None, window_s):
        _, t_i, e = next(x for x in errors if x[0] is r)
        ax_e.semilogy(t_i, e, **r.line(lw=1.0))
    _log_ylim(ax_e, [x[2] for x in errors])
    ax_e.set_xlabel('time (s)')
    ax_e.set_ylabel(r'$\|p - p_d\|$ (mm)')
    ax_e.set_title(f'Cartesian tracking error of the tool point (log scale, {FK_POINTS} '
                   'samples per run)', fontsize=10)
    ax_e.grid(alpha=0.3, which='both')
    fig.suptitle(f'Fig 5: end-effector trajectory, desired and actual ({_names(runs)})')
    _legend(fig)
    caption = ('Fig 5: top, the tool point (forward kinematics of the URDF) of the desired path '
               '(wide grey band; x: its start) and of one run per panel (dot: its start, 0.1 rad '
               'per joint away); the runs join the desired path within the first second and '
               'then lie on the band at this scale. Bottom: the distance between the actual and '
               'the desired tool point in mm, on a log axis from the 1 % quantile of the '
               'values drawn.')
    return Drawn(_save(fig, path), caption)


def fig6_positions(runs: Sequence[_Run], path: Path) -> Drawn:
    """Fig 6: joint positions of every controller and the reference; right: the first
    :data:`REACHING_S` s, where they differ."""
    fig = _figure(13, 8.5)
    axes = fig.subplots(3, 2, gridspec_kw={'width_ratios': [2.2, 1]})
    ref = runs[0].trk
    for j, name in enumerate(JOINT_NAMES):
        full, early = axes[j]
        full.plot(*_envelope(ref.t_s, ref.q_d[:, j]), **REFERENCE, label=r'reference $q_d$')
        m = ref.t_s <= ref.t_s[0] + REACHING_S
        early.plot(ref.t_s[m], ref.q_d[m, j], **REFERENCE)
        for r, width in zip(runs, _widths(len(runs)), strict=True):
            # nested widths: lines that coincide at this scale all stay visible
            full.plot(*_envelope(r.trk.t_s, r.trk.q[:, j]), **r.line(lw=width))
            m = r.trk.t_s <= r.trk.t_s[0] + REACHING_S
            early.plot(r.trk.t_s[m], r.trk.q[m, j], **r.line(lw=1.2))
        full.set_ylabel(f'{name} (rad)')
        full.grid(alpha=0.3)
        early.grid(alpha=0.3)
    axes[0][0].set_title('whole run')
    axes[0][1].set_title(f'first {REACHING_S:g} s (reaching phase)')
    axes[-1][0].set_xlabel('time (s)')
    axes[-1][1].set_xlabel('time (s)')
    fig.suptitle(f'Fig 6: joint positions of {_names(runs)} and the reference')
    _legend(fig)
    caption = ('Fig 6: joint positions q (rad) of each run over the reference q_d of eq 28 '
               '(wide grey band), each run drawn thinner than the one before so that lines that '
               'coincide stay visible. After the reaching phase every run lies on the reference '
               'at this scale (the tracking errors are in Figs 7-9); the right column shows the '
               f'first {REACHING_S:g} s, where the laws differ.')
    return Drawn(_save(fig, path), caption)


def fig_tracking_error(runs: Sequence[_Run], joint: int, path: Path, number: int,
                       window_s: tuple[float, float | None]) -> Drawn:
    """Figs 7-9: tracking error of one joint; lower panel |e| on a log scale over the RMSE
    window, with each law's RMSE (eq 31)."""
    w0, w1 = _window(runs[0].trk, window_s)
    win = metrics.window_text((w0, w1))
    fig = _figure(11, 7.8)
    top, low = fig.subplots(2, 1)
    name = JOINT_NAMES[joint]
    top.axvspan(w0, w1, color='0.92', zorder=0, label=f'RMSE window {win} (eq 31)')
    drawn = []
    for r in _largest_first(runs, joint, window_s):
        t, e = r.trk.t_s, r.trk.error[:, joint]
        top.plot(*_envelope(t, e), **r.line(lw=0.9))
        m = (t >= w0) & (t <= w1)
        if m.any():
            a = _positive(e[m])
            low.semilogy(*_envelope(t[m], a), **r.line(lw=0.6, ls='-'))
            drawn.append(a)
            rmse = float(np.sqrt(np.mean(e[m] ** 2)))
            low.axhline(rmse, color=r.colour, ls=':', lw=1.4)
    if drawn:
        low.plot([], [], color='k', ls=':', lw=1.4, label='RMSE of each law (eq 31)')
    _log_ylim(low, drawn)
    top.set_ylabel(f'$e$ {name} (rad)')
    top.set_xlabel('time (s)')
    top.set_title(f'tracking error $e = q - q_d$, {name}, whole run')
    top.grid(alpha=0.3)
    low.set_ylabel(f'$|e|$ {name} (rad)')
    low.set_xlabel('time (s)')
    low.set_title(f'$|e|$ over the RMSE window {win} (log scale); dotted: RMSE')
    low.grid(alpha=0.3, which='both')
    fig.suptitle(f'Fig {number}: tracking error of {name}, {_names(runs)}')
    _legend(fig)
    caption = (f'Fig {number}: tracking error e = q - q_d of {name} (rad). Top: the whole run; '
               f'the grey band is the window of the RMSE, {win}. Bottom: |e| in that window on '
               'a log axis from the 1 % quantile of the values drawn (the dips are zero '
               'crossings); dotted lines: each law\'s RMSE (eq 31), the numbers of Table 3. The '
               'law with the largest error is drawn first.')
    return Drawn(_save(fig, path), caption)


def fig10_torques(runs: Sequence[_Run], path: Path, window_s: tuple[float, float | None],
                  zoom_s: float = 0.05) -> Drawn:
    """Fig 10: control torques; one whole-run column per controller and a ``zoom_s`` window
    in steady state with every controller."""
    n = len(runs)
    fig = _figure(4.2 * n + 4.6, 8.5)
    axes = fig.subplots(3, n + 1, squeeze=False, gridspec_kw={'width_ratios': [1] * n + [1.3]})
    t_ref = runs[0].trk.t_s
    z0 = _zoom_start(t_ref, window_s[0], zoom_s)
    zoom_order = _largest_first(runs, None, window_s)
    for j, name in enumerate(JOINT_NAMES):
        lo, hi = np.inf, -np.inf
        zoom = axes[j][n]
        for c, r in enumerate(runs):
            full = axes[j][c]
            t, tau = r.trk.t_s, r.trk.tau[:, j]
            if not np.isfinite(tau).any():
                full.text(0.5, 0.5, 'no torque recorded', ha='center', transform=full.transAxes)
                continue
            full.plot(*_envelope(t, tau), color=r.colour, lw=0.6, label=r.name)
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
    subject = f'of {_names(runs)}' if n > 1 else f'of the {runs[0].name} run'
    fig.suptitle(f'Fig 10: control torque {subject}')
    _legend(fig)
    caption = (f'Fig 10: the torque command tau_k (N m) of each run, one column per law so '
               'that one chattering band does not hide another; each row shares its y range, '
               f'that of t >= {window_s[0]:g} s (the start-up transient is cut off). The dark '
               f'grey strip marks the {zoom_s * 1e3:g} ms shown in the right column with every '
               'law, held over each 1 ms step as the plant applies it.')
    return Drawn(_save(fig, path), caption)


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
    drawn = _prepare(runs)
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
