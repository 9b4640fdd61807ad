"""Figs 4-10 of the paper from recorded bags (matplotlib, Agg, PNG), one bag per controller.

* Fig 4: observer estimate psi_hat vs the plant's ground truth psi per joint, and |error|
  (raw and 10 ms mean, log scale); one figure per bag that recorded both.
* Fig 5: end-effector path, desired vs actual, in 3D (forward kinematics of
  :class:`fara_common.model.RobotModel`, subsampled), and the Cartesian error over time.
* Fig 6: joint positions of every controller and the reference.
* Figs 7-9: tracking error of joint 1, 2, 3 for every controller; lower panel |e| on a log
  scale over the steady-state window.
* Fig 10: control torques of every controller, with a 50 ms zoom that shows the chattering.

Figures are made with :class:`matplotlib.figure.Figure` (no pyplot state, no GUI backend).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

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

COLOURS = {'smc': 'tab:red', 'nftsmc': 'tab:blue', 'proposed': 'tab:green'}
OTHER_COLOURS = ('tab:purple', 'tab:orange', 'tab:brown', 'tab:pink', 'tab:olive', 'tab:cyan')
DPI = 110
FK_POINTS = 2000
"""End-effector samples per path in Fig 5 (forward kinematics is per sample)."""
ENVELOPE_BINS = 1500
"""Bins of the min/max envelope a long series is drawn with (see :func:`_envelope`)."""
LOG_FLOOR = 1e-12
"""|e| below this is drawn at this value on log axes (exact zeros have no logarithm)."""


def _figure(w: float, h: float):  # noqa: ANN202 - matplotlib Figure
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=DPI, layout='constrained')


def _save(fig, path: Path) -> Path:  # noqa: ANN001
    """Write the PNG whole or not at all (a full disk leaves no truncated file)."""
    from fara_bringup.files import write_atomically

    return write_atomically(path, lambda f: fig.savefig(f, format='png'))


class _Run:
    """One bag as drawn: label, colour, aligned tracking samples."""

    def __init__(self, run: RunData, name: str, colour: str) -> None:
        self.run = run
        self.name = name
        self.colour = colour
        self.trk: Tracking = tracking(run)


def _prepare(runs: Sequence[RunData]) -> list[_Run]:
    labels = [label(r) for r in runs]
    out = []
    spare = iter(OTHER_COLOURS * 4)
    for r, lab in zip(runs, labels, strict=False):
        name = lab if labels.count(lab) == 1 else f'{lab} ({r.name})'
        colour = COLOURS.get(lab) if labels.count(lab) == 1 else None
        out.append(_Run(r, name, colour or next(spare)))
    return out


def _log(x: FloatArray) -> FloatArray:
    return np.maximum(np.abs(x), LOG_FLOOR)


def _envelope(t: FloatArray, y: FloatArray,
              bins: int = ENVELOPE_BINS) -> tuple[FloatArray, FloatArray]:
    """``(t, y)`` reduced to the min and max of ``y`` in each of ``bins`` equal index bins:
    drawn as a line it covers the same pixels as the full series (a 30 s run has 30 000
    samples, a panel ~1500 pixels), at a fraction of the drawing time."""
    n = t.size
    if n <= 4 * bins:
        return t, y
    per = n // bins
    m = per * bins
    yb = y[:m].reshape(bins, per)
    i_min = np.argmin(yb, axis=1) + np.arange(bins) * per
    i_max = np.argmax(yb, axis=1) + np.arange(bins) * per
    idx = np.sort(np.concatenate([i_min, i_max, np.arange(m, n)]))
    return t[idx], y[idx]


def _zoom_start(t: FloatArray, t0: float, width: float) -> float:
    """Start of the zoom window: the middle of the steady-state window, on a 10 ms grid."""
    mid = 0.5 * (max(t0, float(t[0])) + float(t[-1]))
    start = min(mid, float(t[-1]) - width)
    return max(float(t[0]), round(start, 2))


def fig4_observer(r: _Run, path: Path) -> Path | None:
    """Fig 4 for one bag, or None if it lacks the estimate or the truth."""
    obs = observer_track(r.run)
    if obs is None or obs.t_s.size < 2:
        return None
    t = obs.t_s
    n = max(1, int(round(OBSERVER_SMOOTH_S / float(np.median(np.diff(t))))))
    err = obs.psi_hat - obs.psi
    err_s = metrics.moving_average(obs.psi_hat, n) - obs.psi
    fig = _figure(12, 8.5)
    axes = fig.subplots(3, 2, sharex=True)
    for j, name in enumerate(JOINT_NAMES):
        a, b = axes[j]
        a.plot(*_envelope(t, obs.psi_hat[:, j]), color=r.colour, lw=0.6, alpha=0.8,
               label=r'estimate $\hat\psi$')
        a.plot(*_envelope(t, obs.psi[:, j]), color='k', lw=1.2, ls='--',
               label=r'ground truth $\psi$')
        a.set_ylabel(f'{name}: torque (N m)')
        a.grid(alpha=0.3)
        b.semilogy(*_envelope(t, _log(err[:, j])), color=r.colour, lw=0.5, alpha=0.35,
                   label='raw')
        b.semilogy(*_envelope(t, _log(err_s[:, j])), color='k', lw=0.9,
                   label=f'{OBSERVER_SMOOTH_S * 1e3:g} ms mean of estimate')
        b.set_ylabel(r'$|\hat\psi - \psi|$ (N m)')
        b.grid(alpha=0.3, which='both')
        if j == 0:
            a.set_title('lumped uncertainty torque: estimate vs ground truth')
            b.set_title('estimation error (log scale)')
            a.legend(loc='upper right', fontsize=8)
            b.legend(loc='upper right', fontsize=8)
    axes[-1][0].set_xlabel('time (s)')
    axes[-1][1].set_xlabel('time (s)')
    fig.suptitle(f'Fig 4: USOSMDO disturbance estimation ({r.name})')
    return _save(fig, path)


def _tool_path(q: FloatArray, model) -> tuple[np.ndarray, FloatArray]:  # noqa: ANN001
    """Sample indices (at most FK_POINTS, evenly spread) and the tool positions there (m)."""
    idx = np.unique(np.linspace(0, q.shape[0] - 1, min(FK_POINTS, q.shape[0])).astype(int))
    return idx, np.array([model.tool_position(np.ascontiguousarray(q[i])) for i in idx])


def fig5_end_effector(runs: Sequence[_Run], path: Path) -> Path:
    """Fig 5: tool path in 3D, desired vs every controller, and the Cartesian error."""
    from fara_common.model import RobotModel

    model = RobotModel()
    fig = _figure(13, 6)
    ax3 = fig.add_subplot(1, 2, 1, projection='3d')
    ax_e = fig.add_subplot(1, 2, 2)
    ref = runs[0].trk
    idx, p_d = _tool_path(ref.q_d, model)
    for r in runs:
        i, p = _tool_path(r.trk.q, model)
        _, p_ref = _tool_path(r.trk.q_d, model)
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], color=r.colour, lw=1.0, label=r.name)
        ax3.scatter(*p[0], color=r.colour, s=15)
        ax_e.semilogy(r.trk.t_s[i], np.maximum(np.linalg.norm(p - p_ref, axis=1) * 1e3,
                                               LOG_FLOOR), color=r.colour, lw=1.0, label=r.name)
    ax3.plot(p_d[:, 0], p_d[:, 1], p_d[:, 2], color='k', ls='--', lw=1.5, label='desired')
    ax3.set_xlabel('x (m)')
    ax3.set_ylabel('y (m)')
    ax3.set_zlabel('z (m)')
    ax3.set_title('tool point path (dots: start)')
    ax3.legend(loc='upper left', fontsize=8)
    ax_e.set_xlabel('time (s)')
    ax_e.set_ylabel(r'$\|p - p_d\|$ (mm)')
    ax_e.set_title(f'Cartesian tracking error ({FK_POINTS} samples per run)')
    ax_e.grid(alpha=0.3, which='both')
    ax_e.legend(fontsize=8)
    fig.suptitle('Fig 5: end-effector trajectory, desired vs actual')
    return _save(fig, path)


def fig6_positions(runs: Sequence[_Run], path: Path) -> Path:
    """Fig 6: joint positions of every controller and the reference."""
    fig = _figure(11, 8.5)
    axes = fig.subplots(3, 1, sharex=True)
    ref = runs[0].trk
    for j, name in enumerate(JOINT_NAMES):
        ax = axes[j]
        for r in runs:
            ax.plot(*_envelope(r.trk.t_s, r.trk.q[:, j]), color=r.colour, lw=1.0, label=r.name)
        ax.plot(*_envelope(ref.t_s, ref.q_d[:, j]), color='k', ls='--', lw=1.2,
                label=r'reference $q_d$')
        ax.set_ylabel(f'{name} (rad)')
        ax.grid(alpha=0.3)
    axes[0].legend(loc='upper right', fontsize=8, ncol=len(runs) + 1)
    axes[0].set_title('joint positions')
    axes[-1].set_xlabel('time (s)')
    fig.suptitle('Fig 6: joint positions of every controller vs the reference')
    return _save(fig, path)


def fig_tracking_error(runs: Sequence[_Run], joint: int, path: Path, number: int,
                       window_s: tuple[float, float | None]) -> Path:
    """Figs 7-9: tracking error of one joint; lower panel |e| on a log scale from t0."""
    t0 = window_s[0]
    fig = _figure(11, 7.5)
    top, low = fig.subplots(2, 1)
    name = JOINT_NAMES[joint]
    for r in runs:
        t, e = r.trk.t_s, r.trk.error[:, joint]
        top.plot(*_envelope(t, e), color=r.colour, lw=0.9, label=r.name)
        m = t >= t0
        if window_s[1] is not None:
            m &= t <= window_s[1]
        if m.any():
            low.semilogy(*_envelope(t[m], _log(e[m])), color=r.colour, lw=0.6, label=r.name)
            rmse = float(np.sqrt(np.mean(e[m] ** 2)))
            low.axhline(rmse, color=r.colour, ls=':', lw=1.2)
    top.set_ylabel(f'$e$ {name} (rad)')
    top.set_xlabel('time (s)')
    top.set_title(f'tracking error $e = q - q_d$, {name}, whole run')
    top.grid(alpha=0.3)
    top.legend(fontsize=8)
    top.axvspan(t0, runs[0].trk.t_s[-1] if window_s[1] is None else window_s[1],
                color='0.9', zorder=0)
    low.set_ylabel(f'$|e|$ {name} (rad)')
    low.set_xlabel('time (s)')
    low.set_title(f'steady state from {t0:g} s (log scale; dotted: RMSE of eq 31)')
    low.grid(alpha=0.3, which='both')
    fig.suptitle(f'Fig {number}: tracking error of {name}')
    return _save(fig, path)


def fig10_torques(runs: Sequence[_Run], path: Path, window_s: tuple[float, float | None],
                  zoom_s: float = 0.05) -> Path:
    """Fig 10: control torques; right column a ``zoom_s`` window in steady state."""
    fig = _figure(13, 8.5)
    axes = fig.subplots(3, 2, gridspec_kw={'width_ratios': [2, 1]})
    t_ref = runs[0].trk.t_s
    z0 = _zoom_start(t_ref, window_s[0], zoom_s)
    for j, name in enumerate(JOINT_NAMES):
        full, zoom = axes[j]
        lo, hi = np.inf, -np.inf
        for r in runs:
            t, tau = r.trk.t_s, r.trk.tau[:, j]
            if not np.isfinite(tau).any():
                continue  # no /reference effort recorded
            full.plot(*_envelope(t, tau), color=r.colour, lw=0.6, alpha=0.75, label=r.name)
            steady = tau[t >= window_s[0]]
            if steady.size:
                lo, hi = min(lo, float(np.nanmin(steady))), max(hi, float(np.nanmax(steady)))
            m = (t >= z0) & (t <= z0 + zoom_s)
            zoom.step(t[m], tau[m], where='post', color=r.colour, lw=0.9, label=r.name)
        full.axvspan(z0, z0 + zoom_s, color='0.8', zorder=0)
        if hi > lo:  # y range of the steady state: the start-up transient would flatten it
            pad = 0.08 * (hi - lo)
            full.set_ylim(lo - pad, hi + pad)
        full.set_ylabel(rf'$\tau$ {name} (N m)')
        zoom.set_ylabel(rf'$\tau$ {name} (N m)')
        full.grid(alpha=0.3)
        zoom.grid(alpha=0.3)
    axes[0][0].set_title(f'control torque, whole run (y range: t >= {window_s[0]:g} s; '
                         'grey: zoom window)')
    axes[0][1].set_title(f'zoom: {zoom_s * 1e3:g} ms from {z0:g} s (held per step)')
    axes[0][0].legend(fontsize=8, loc='upper right')
    axes[-1][0].set_xlabel('time (s)')
    axes[-1][1].set_xlabel('time (s)')
    fig.suptitle('Fig 10: control torques of every controller (chattering)')
    return _save(fig, path)


def make_figures(
    runs: Sequence[RunData],
    out_dir: str | Path,
    window_s: tuple[float, float | None] = DEFAULT_WINDOW_S,
    zoom_s: float = 0.05,
) -> list[Path]:
    """Write Figs 4-10 for ``runs`` (one per controller, overlaid) into ``out_dir``."""
    if not runs:
        raise AnalysisError('no bag to plot')
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AnalysisError(f'cannot create the plot directory {out}: {exc.strerror}') from exc
    drawn = _prepare(runs)
    paths: list[Path] = []
    for r in drawn:
        safe = ''.join(c if c.isalnum() or c in '-_' else '_' for c in r.name)
        p = fig4_observer(r, out / f'fig4_observer_{safe}.png')
        if p is not None:
            paths.append(p)
    paths.append(fig5_end_effector(drawn, out / 'fig5_end_effector_path.png'))
    paths.append(fig6_positions(drawn, out / 'fig6_joint_positions.png'))
    for j in range(len(JOINT_NAMES)):
        name = f'fig{7 + j}_tracking_error_joint{j + 1}.png'
        paths.append(fig_tracking_error(drawn, j, out / name, 7 + j, window_s))
    paths.append(fig10_torques(drawn, out / 'fig10_control_torques.png', window_s, zoom_s))
    return paths
