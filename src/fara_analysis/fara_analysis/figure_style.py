"""Style tables and plotting helpers of the figures (:mod:`fara_analysis.figures`).

* Style tables: colour and line style of each law, spare ones, the reference band, DPI.
* Runs as drawn: :class:`DrawnRun` (label, colour, line style, tracking), :func:`prepare_runs`.
* Figure helpers: a constrained figure, atomic PNG save, one legend below the panels.
* Ordering and names: line widths, "a, b and c", the runs by decreasing RMSE.
* Log axes: ``|x|`` without exact zeros, y limits from the :data:`LOG_QUANTILE` quantile.
* Long series: the min/max :func:`envelope_of`.
* Windows: the start of the zoom window, the RMSE window clipped to the run.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from pathlib import Path

import numpy as np

from fara_analysis import metrics
from fara_analysis.bag import RunData
from fara_analysis.report import Tracking, label, tracking
from fara_common.mathutil import FloatArray
from fara_controller.laws import LAWS

COLOURS: dict[str, str] = {name: spec.colour for name, spec in LAWS.items()}
"""Colour of each law (declared with it)."""
STYLES: dict[str, str] = {name: spec.linestyle for name, spec in LAWS.items()}
"""Line style of each law (declared with it: the two sliding-mode baselines, which chatter
alike, differ in style as well as colour)."""
OTHER_COLOURS = ('tab:purple', 'tab:orange', 'tab:brown', 'tab:pink', 'tab:olive', 'tab:cyan')
OTHER_STYLES = ('-.', ':', '-', '--')
REFERENCE = {'color': '0.55', 'lw': 5.0, 'alpha': 0.45, 'solid_capstyle': 'butt'}
"""The reference / desired path: a wide light band under the actual lines."""
DPI = 110
ENVELOPE_BINS = 1500
"""Bins of the min/max envelope a long series is drawn with (see :func:`envelope_of`)."""
LOG_QUANTILE = 0.01
"""A log axis starts at this quantile of the positive values drawn (rounded down to a decade):
a zero crossing of the error (or its exact zero at t = 0) would otherwise stretch it to
1e-12."""


def new_figure(w: float, h: float):  # noqa: ANN202 - matplotlib Figure
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), dpi=DPI, layout='constrained')


def save_figure(fig, path: Path) -> Path:  # noqa: ANN001
    """Write the PNG whole or not at all (a full disk leaves no truncated file)."""
    from fara_common.cli.files import write_atomically

    return write_atomically(path, lambda f: fig.savefig(f, format='png'))


def place_legend(fig, ncol: int | None = None) -> None:  # noqa: ANN001
    """One legend for the whole figure, below the panels (off the data)."""
    seen: dict[str, object] = {}
    for ax in fig.axes:
        for handle, text in zip(*ax.get_legend_handles_labels()):
            if not text.startswith('_'):
                seen.setdefault(text, handle)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc='outside lower center',
                   ncol=ncol or len(seen), frameon=False, fontsize=9)


class DrawnRun:
    """One bag as drawn: label, colour, line style, aligned tracking samples."""

    def __init__(self, run: RunData, name: str, colour: str, style: str) -> None:
        self.run = run
        self.name = name
        self.colour = colour
        self.style = style
        self.trk: Tracking = tracking(run)

    def line(self, **kw: object) -> dict[str, object]:
        return {'color': self.colour, 'ls': self.style, 'label': self.name, **kw}


def prepare_runs(runs: Sequence[RunData]) -> list[DrawnRun]:
    labels = [label(r) for r in runs]
    out = []
    spare = iter(OTHER_COLOURS * 4)
    spare_style = iter(OTHER_STYLES * 8)
    for r, lab in zip(runs, labels, strict=False):
        unique = labels.count(lab) == 1
        name = lab if unique else f'{lab} ({r.name})'
        colour = COLOURS.get(lab) if unique else None
        style = STYLES.get(lab) if unique else None
        out.append(DrawnRun(r, name, colour or next(spare), style or next(spare_style)))
    return out


def line_widths(n: int) -> list[float]:
    """Line widths from wide (drawn first) to thin (drawn last)."""
    return [2.8] if n == 1 else list(np.linspace(2.8, 0.9, n))


def run_names(runs: Sequence[DrawnRun]) -> str:
    """``smc``, ``smc and proposed``, ``smc, ctc and proposed``."""
    names = [r.name for r in runs]
    return names[0] if len(names) == 1 else ', '.join(names[:-1]) + ' and ' + names[-1]


def largest_first(runs: Sequence[DrawnRun], joint: int | None,
                   window_s: tuple[float, float | None]) -> list[DrawnRun]:
    """The runs by decreasing RMSE over the window (of ``joint``, or of the worst joint), so
    the smaller errors are drawn on top of the larger ones."""
    def size(r: DrawnRun) -> float:
        try:
            e = metrics.rmse(r.trk.t_s, r.trk.error, window_s[0], window_s[1])
        except Exception:  # noqa: BLE001 - no sample in the window: draw it first
            return math.inf
        v = float(e[joint] if joint is not None else np.max(e))
        return v if math.isfinite(v) else math.inf

    return sorted(runs, key=size, reverse=True)


def positive_only(x: FloatArray) -> FloatArray:
    """``|x|`` with exact zeros as NaN (a log axis has no place for them)."""
    a = np.abs(np.asarray(x, dtype=float))
    return np.where(a > 0, a, np.nan)


def log_ylim(ax, values: Sequence[FloatArray]) -> None:  # noqa: ANN001
    """The y range of a log axis from the data drawn: from the :data:`LOG_QUANTILE` quantile
    of the positive values (down to its decade) to their maximum (up to its decade)."""
    pos = np.concatenate([np.ravel(v) for v in values]) if values else np.array([])
    pos = pos[np.isfinite(pos) & (pos > 0)]
    if pos.size == 0:
        return
    lo = 10.0 ** math.floor(math.log10(float(np.quantile(pos, LOG_QUANTILE))))
    hi = 10.0 ** math.ceil(math.log10(float(pos.max())))
    ax.set_ylim(lo, hi if hi > lo else lo * 10)


def envelope_of(t: FloatArray, y: FloatArray,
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


def zoom_start(t: FloatArray, t0: float, width: float) -> float:
    """Start of the zoom window: the middle of the steady-state window, on a 10 ms grid."""
    mid = 0.5 * (max(t0, float(t[0])) + float(t[-1]))
    start = min(mid, float(t[-1]) - width)
    return max(float(t[0]), round(start, 2))


def window_of(trk: Tracking, window_s: tuple[float, float | None]) -> tuple[float, float]:
    t1 = float(trk.t_s[-1]) if window_s[1] is None else min(window_s[1], float(trk.t_s[-1]))
    return window_s[0], t1
