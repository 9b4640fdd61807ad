"""The tuning study's figures, two per condition.

``tuning_<condition>.png``: both panels chattering (x) against worst-joint RMSE (y), log axes;
a law's colour is the suite's (``COLOURS``) and its front marker its own (:data:`MARKERS`);
solid line and filled markers with the observer term, dashed and hollow without; every seed's
front is drawn (thin). Left: every converged search evaluation of every seed (small faint
dots) and each search's front; the reference (configured gains on the nominal sample): a star
for the paper's printed gains (proposed, Table 2), a diamond for our defaults, filled with the
observer term, hollow (transparent) without, and a small black cross beside it (never on it)
if a run did not converge. Right: the held-out means of the re-evaluated front points (a
coloured cross: not every held-out run converged), each search's held-out front, the
references' held-out means, and per variant its best held-out RMSE (unconstrained): the
median over seeds as a large marker at the chosen points' median chattering, with its 95 %
interval as a vertical bar (hollow markers are transparent). Markers that would cover each
other (:data:`CLASH_FACTOR`) are fanned out sideways, each joined to its true position (a dot)
by a thin line. The axes span the fronts and references of both panels (the clouds may run
off them), so the panels compare directly.

``tuning_<condition>_intervals.png``: left, per variant the best held-out RMSE at each
chattering level (marker: the median over seeds; bar: the 95 % interval; an arrow at the edge:
the bound is off the axis or infinite, i.e. no point within the level on some replicates; a
hollow marker at the right edge: no point within the level at all); right, each comparison's
RMSE ratio with its interval and verdict (filled green: holds, filled red with a white cross:
refuted, hollow grey: not distinguishable), a line at 1; a ratio of 0 or inf (one side
without a point within the level) sits at the edge.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

from matplotlib.transforms import offset_copy
import numpy as np

from fara_controller.laws import LAWS
from fara_studies.common import COLOURS, new_figure, save
from fara_studies.tuning.analysis import SearchResult
from fara_studies.tuning.claims import Assessment
from fara_studies.tuning.levels import UNCONSTRAINED
from fara_studies.tuning.search import Variant
from fara_studies.tuning.verdict import HOLDS, REFUTED

MARKERS: dict[str, str] = {name: spec.marker for name, spec in LAWS.items()}
"""Front markers per law, so that fronts that overlap stay apart."""
LEVEL_MARKERS = {'unconstrained': 'o', 'configured': 's', 'cap': 'D'}
VERDICT_COLOURS = {HOLDS: 'tab:green', REFUTED: 'tab:red'}
UNDECIDED_COLOUR = '0.45'
ROW_IN = 0.6
"""Height of one variant or comparison in the intervals figure (inches)."""
LEVEL_STEP = 0.28
"""Vertical distance between two levels' bars in a row (rows): 12 points, more than a marker."""
CLASH_FACTOR = 1.3
"""Two markers closer than this times their mean size are fanned out, spaced by this times
the largest (a margin for the layout, which shrinks the axes after the markers are placed)."""


def _style(v: Variant) -> dict[str, Any]:
    colour = COLOURS.get(v.law, 'k')
    return {'color': colour, 'ls': '-' if v.observer else '--',
            'mfc': colour if v.observer else 'white', 'mec': colour,
            'marker': MARKERS.get(v.law, 'o')}


def _limits(values: Sequence[float | None]) -> tuple[float, float]:
    v = np.array([x for x in values if x is not None and np.isfinite(x) and x > 0])
    if v.size == 0:
        return (1e-3, 1.0)
    lo, hi = np.log10(v.min()), np.log10(v.max())
    pad = max(0.25, 0.08 * (hi - lo))
    return (10 ** (lo - pad), 10 ** (hi + pad))


@dataclass
class Mark:
    """A marker placed after the axes' limits are known: ``draw(transform)`` draws it at
    ``(x, y)`` through ``transform`` (data coordinates, perhaps offset sideways); ``size``: its
    marker size (points)."""

    x: float
    y: float
    size: float
    draw: Callable[[Any], None]


def _points(ax: Any, x: float, y: float) -> tuple[float, float]:
    """(x, y) on log axes as points from the axes' lower left corner."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    box = ax.get_window_extent()
    scale = 72.0 / ax.figure.dpi
    fx = (math.log10(x) - math.log10(x0)) / (math.log10(x1) - math.log10(x0))
    fy = (math.log10(y) - math.log10(y0)) / (math.log10(y1) - math.log10(y0))
    return (fx * box.width * scale, fy * box.height * scale)


def clusters(positions: Sequence[tuple[float, float]], sizes: Sequence[float]
             ) -> list[list[int]]:
    """Groups of markers (positions and sizes in points) chained by overlaps: two markers
    overlap if their centres are closer than CLASH_FACTOR times their mean size."""
    groups: list[list[int]] = []
    for i, p in enumerate(positions):
        near = [g for g in groups if any(
            math.dist(p, positions[j]) < CLASH_FACTOR * (sizes[i] + sizes[j]) / 2 for j in g)]
        merged = [i] + [j for g in near for j in g]
        groups = [g for g in groups if g not in near] + [sorted(merged)]
    return sorted(groups)


def fan(positions: Sequence[tuple[float, float]], sizes: Sequence[float]) -> list[float]:
    """Sideways shifts (points) that keep markers apart: a group of overlapping markers
    (:func:`clusters`) is laid out in a row about its mean x, in the order of their x, spaced
    by CLASH_FACTOR times its largest size; groups that then overlap are merged and laid out
    again, until none do."""
    groups = clusters(positions, sizes)
    while True:
        shift = [0.0] * len(positions)
        for g in groups:
            if len(g) < 2:
                continue
            order = sorted(g, key=lambda i: positions[i])
            centre = sum(positions[i][0] for i in g) / len(g)
            step = CLASH_FACTOR * max(sizes[i] for i in g)
            for rank, i in enumerate(order):
                shift[i] = centre + (rank - (len(g) - 1) / 2) * step - positions[i][0]
        moved = [(x + d, y) for (x, y), d in zip(positions, shift)]
        label = {i: n for n, g in enumerate(groups) for i in g}
        for c in clusters(moved, sizes):
            ids = {label[i] for i in c}
            for i in label:
                if label[i] in ids:
                    label[i] = min(ids)
        merged = sorted(sorted(i for i in label if label[i] == n) for n in set(label.values()))
        if merged == groups:
            return shift
        groups = merged


def place(ax: Any, marks: Sequence[Mark]) -> None:
    """Draw ``marks`` on log axes whose limits are set, shifted sideways where they would
    overlap (:func:`fan`), each shifted one joined by a thin line to its position (a dot)."""
    shifts = fan([_points(ax, m.x, m.y) for m in marks], [m.size for m in marks])
    for m, dx in zip(marks, shifts):
        moved = offset_copy(ax.transData, fig=ax.figure, x=dx, y=0.0, units='points')
        if dx:
            ax.plot([m.x], [m.y], ls='none', marker='.', ms=3, color='k', zorder=5)
            ax.annotate('', xy=(m.x, m.y), xycoords='data', xytext=(dx, 0.0),
                        textcoords='offset points',
                        arrowprops={'arrowstyle': '-', 'lw': 0.6, 'color': '0.3',
                                    'shrinkA': 0, 'shrinkB': 0}, zorder=5)
        m.draw(moved)


def _ref_marker(v: Variant) -> str:
    return '*' if v.law == 'proposed' else 'D'


def _reference(ax: Any, v: Variant, x: float, y: float, converged: bool) -> Mark:
    """The configured gains' marker: filled with the observer term, hollow (transparent, so
    nothing under it is covered) without; a small black cross beside it, up and right, if a
    run did not converge."""
    colour = COLOURS.get(v.law, 'k')
    if v.observer:
        kw: dict[str, Any] = {'color': colour, 'mec': 'k', 'mew': 0.8}
    else:
        kw = {'color': colour, 'mfc': 'none', 'mec': colour, 'mew': 1.8}
    size = 12 if v.law == 'proposed' else 9

    def draw(transform: Any) -> None:
        ax.plot([x], [y], _ref_marker(v), ms=size, zorder=6, transform=transform, **kw)
        if not converged:
            beside = offset_copy(transform, fig=ax.figure, x=size * 0.75, y=size * 0.75,
                                 units='points')
            ax.plot([x], [y], 'x', ms=5, color='k', mew=1.2, zorder=7, transform=beside)
    return Mark(x, y, size * 1.5 if not converged else size, draw)


def _best_mark(ax: Any, v: Variant, x: float, value: float, low: float, high: float) -> Mark:
    st = _style(v)
    hollow = {} if v.observer else {'mfc': 'none', 'mec': st['color'], 'mew': 1.8}

    def draw(transform: Any) -> None:
        err = [[value - low], [high - value]] if math.isfinite(high) else [[value - low], [0]]
        ax.errorbar([x], [value], yerr=err, fmt=st['marker'], ms=10, color=st['color'],
                    **({'mfc': st['color'], 'mec': 'k', 'mew': 1.0} | hollow),
                    ecolor=st['color'], elinewidth=2.0, capsize=4, zorder=8,
                    transform=transform)
    return Mark(x, value, 10, draw)


def front_figure(results: Sequence[SearchResult], assessment: Assessment | None,
                 condition: str, figures: Path) -> str:
    """Draw the condition's front figure (module docstring); returns its markdown image
    line. ``results``: every search of the condition, every seed."""
    fig, axes = new_figure(2, width=6.2, height=5.4)
    left, right = axes[0]
    xs: list[float] = []
    ys: list[float] = []
    handles = []
    left_marks: list[Mark] = []
    right_marks: list[Mark] = []
    by_variant: dict[Variant, list[SearchResult]] = {}
    for s in results:
        by_variant.setdefault(s.variant, []).append(s)
    for v, mine in by_variant.items():
        st = _style(v)
        cloud = [r for s in mine for r in s.evaluations if r['converged']]
        if cloud:
            left.scatter([r['chattering_worst_nm'] for r in cloud],
                         [r['rmse_worst_rad'] for r in cloud], s=6, color=st['color'],
                         alpha=0.25, linewidths=0)
        for s in mine:
            if s.front:
                x = [r['chattering_worst_nm'] for r in s.front]
                y = [r['rmse_worst_rad'] for r in s.front]
                left.plot(x, y, marker=st['marker'], ms=3.5, lw=0.9, color=st['color'],
                          ls=st['ls'], mfc=st['mfc'], mec=st['mec'], alpha=0.8)
                xs += x
                ys += y
            held = list(s.held_front)
            if held:
                x = [p.chattering for p in held]
                y = [p.rmse for p in held]
                right.plot(x, y, marker=st['marker'], ms=3.5, lw=0.9, color=st['color'],
                           ls=st['ls'], mfc=st['mfc'], mec=st['mec'], alpha=0.8)
                xs += x  # type: ignore[arg-type]
                ys += y  # type: ignore[arg-type]
            shaky = [p for p in s.points if not p.ok and p.rmse is not None
                     and p.chattering is not None]
            if shaky:
                right.scatter([p.chattering for p in shaky], [p.rmse for p in shaky],
                              marker='x', s=14, color=st['color'], linewidths=0.9,
                              alpha=0.7)
        fronts = [len(s.front) for s in mine]
        conv = sum(s.converged for s in mine)
        evals = sum(len(s.evaluations) for s in mine)
        seeds = len(mine)
        size = (f'{min(fronts)}-{max(fronts)}' if min(fronts) != max(fronts)
                else f'{fronts[0]}')
        (h,) = left.plot([], [], color=st['color'], ls=st['ls'], marker=st['marker'],
                         mfc=st['mfc'], mec=st['mec'],
                         label=f'{v.name}: {seeds} seed(s), {size} front points per seed, '
                         f'{conv} of {evals} converged')
        handles.append(h)
        s0 = mine[0]  # the references are the same in every seed
        ref = s0.reference
        if ref is not None and ref['rmse_worst_rad'] and ref['chattering_worst_nm']:
            left_marks.append(_reference(left, v, ref['chattering_worst_nm'],
                                         ref['rmse_worst_rad'], ref['converged']))
            xs.append(ref['chattering_worst_nm'])
            ys.append(ref['rmse_worst_rad'])
        rh = s0.reference_held
        if rh is not None and rh.rmse is not None and rh.chattering is not None:
            right_marks.append(_reference(right, v, rh.chattering, rh.rmse, rh.ok))
            xs.append(rh.chattering)
            ys.append(rh.rmse)
        best = assessment.best.get((v, UNCONSTRAINED)) if assessment else None
        chat = best.chattering() if best is not None else None
        if best is not None and chat is not None and math.isfinite(best.interval.value):
            i = best.interval
            right_marks.append(_best_mark(right, v, chat, i.value, i.low, i.high))
            xs.append(chat)
            ys += [i.value, i.low] + ([i.high] if math.isfinite(i.high) else [])
    xlim, ylim = _limits(xs), _limits(ys)
    for ax, title in ((left, f'{condition}: searched (each run on its own sample)'),
                      (right, f'{condition}: held-out means, best per variant')):
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set(xlabel='chattering: worst-joint mean |tau_k - tau_(k-1)| (N m per step)',
               ylabel='worst-joint RMSE, eq 31 (rad)', title=title)
        ax.grid(True, which='both', alpha=0.25)
    place(left, left_marks)
    place(right, right_marks)
    markers = [
        left.plot([], [], '*', ms=12, color='0.6', mec='k', label="the paper's gains "
                  '(proposed, Table 2), filled: with the observer, hollow: without')[0],
        left.plot([], [], 'D', ms=9, color='0.6', mec='k', label='our defaults (SMC, NFTSMC, '
                  'PD), filled/hollow likewise')[0],
        left.plot([], [], 'x', ms=5, color='k', mew=1.2, label='beside a star or diamond: '
                  'not every run of the configured gains converged')[0],
        left.plot([], [], 'x', ms=5, color='0.5', mew=0.9, label='coloured cross (right): a '
                  'front point that did not converge on every held-out sample')[0],
        left.errorbar([np.nan], [np.nan], yerr=[[np.nan], [np.nan]], fmt='o', ms=9,
                      color='0.5', mec='k', capsize=4,
                      label='large marker with bar (right): best held-out RMSE, median over '
                      'seeds, 95 % interval'),
    ]
    fig.legend(handles=handles + markers, loc='lower center', ncol=2, fontsize=7.5,
               frameon=False)
    fig.tight_layout(rect=(0, 0.05 + 0.028 * ((len(handles) + len(markers) + 1) // 2), 1, 1))
    return save(fig, figures, f'tuning_{condition}', tight=False)


def _clip(x: float, lim: tuple[float, float]) -> float:
    return min(max(x, lim[0]), lim[1])


def _bar(ax: Any, y: float, value: float, low: float, high: float, lim: tuple[float, float],
         marker: str, colour: str, filled: bool, crossed: bool = False) -> None:
    """One horizontal interval bar on a log x axis with limits ``lim``; an infinite or
    off-axis end is drawn as an arrow at the edge."""
    lo, hi = _clip(low, lim), _clip(high, lim)
    ax.plot([lo, hi], [y, y], color=colour, lw=1.6, solid_capstyle='butt', zorder=3)
    for end, bound, arrow in ((lo, low, '<'), (hi, high, '>')):
        if bound < lim[0] or bound > lim[1]:
            ax.plot([end], [y], arrow, ms=6, color=colour, zorder=4)
        else:
            ax.plot([end], [y], '|', ms=5, color=colour, mew=1.0, zorder=4)
    v = _clip(value, lim)  # 0 or inf (one side has no point): at the edge, unclipped
    ax.plot([v], [y], marker, ms=7, color=colour, mfc=colour if filled else 'white',
            mec=colour, mew=1.4, zorder=5, clip_on=False)
    if crossed:
        ax.plot([v], [y], 'x', ms=5, color='white', mew=1.4, zorder=6, clip_on=False)


def _missing(ax: Any, y: float, lim: tuple[float, float], marker: str, colour: str,
             text: str) -> None:
    """A level without a value: its marker, hollow, at the right edge, and ``text``."""
    ax.plot([lim[1]], [y], marker, ms=6, mfc='none', mec=colour, mew=1.0, clip_on=False,
            zorder=5)
    ax.annotate(text, (lim[1], y), xytext=(-7, 0), textcoords='offset points', ha='right',
                va='center', fontsize=6.5, color=colour)


def _span(values: Sequence[float]) -> tuple[float, float]:
    v = [x for x in values if math.isfinite(x) and x > 0]
    if not v:
        return (0.1, 10.0)
    lo, hi = math.log10(min(v)), math.log10(max(v))
    pad = max(0.15, 0.06 * (hi - lo))
    return (10 ** (lo - pad), 10 ** (hi + pad))


def intervals_figure(a: Assessment, figures: Path) -> str:
    """Draw the condition's intervals figure (module docstring); returns its markdown image
    line."""
    levels = [lv for lv in a.levels if lv.usable]
    variants = list(dict.fromkeys(b.variant for b in a.best.values()))
    claims = list(dict.fromkeys(c.claim for c in a.comparisons))
    rows = max(len(variants), len(claims), 1)
    height = 1.6 + ROW_IN * rows
    fig, axes = new_figure(2, width=6.4, height=height)
    left, right = axes[0]
    offsets = {lv.key: (i - (len(levels) - 1) / 2) * LEVEL_STEP for i, lv in enumerate(levels)}
    lim = _span([x for b in a.best.values()
                 for x in (b.interval.value, b.interval.low, b.interval.high)])
    for row, v in enumerate(variants):
        colour = COLOURS.get(v.law, 'k')
        for lv in levels:
            b = a.best[(v, lv.key)]
            i = b.interval
            y = row + offsets[lv.key]
            marker = LEVEL_MARKERS.get(lv.key, 'o')
            if not math.isfinite(i.low):
                _missing(left, y, lim, marker, colour, 'no point within the level')
                continue
            _bar(left, y, i.value, i.low, i.high, lim, marker, colour, v.observer)
    left.set_yticks(range(len(variants)), [v.name for v in variants])
    left.set_xscale('log')
    left.set_xlim(*lim)
    left.set_ylim(len(variants) - 0.5, -0.5)
    left.set(xlabel='best held-out worst-joint RMSE (rad): median over seeds, 95 % interval',
             title=f'{a.condition}: best held-out RMSE per variant')
    left.grid(True, axis='x', which='both', alpha=0.25)
    rlim = _span([x for c in a.comparisons for x in (c.ratio.value, c.ratio.low, c.ratio.high)]
                 + [1.0])
    for row, claim in enumerate(claims):
        for c in (c for c in a.comparisons if c.claim == claim):
            y = row + offsets[c.level.key]
            colour = VERDICT_COLOURS.get(c.verdict.verdict, UNDECIDED_COLOUR)
            marker = LEVEL_MARKERS.get(c.level.key, 'o')
            if not c.ratio.defined:
                _missing(right, y, rlim, marker, colour, 'no ratio')
                continue
            _bar(right, y, c.ratio.value, c.ratio.low, c.ratio.high, rlim, marker, colour,
                 c.verdict.verdict in VERDICT_COLOURS, c.verdict.verdict == REFUTED)
    right.axvline(1.0, color='k', lw=0.8, zorder=1)
    right.set_yticks(range(len(claims)), [f'{c.better.name} vs {c.worse.name}'
                                          for c in claims])
    right.set_xscale('log')
    right.set_xlim(*rlim)
    right.set_ylim(max(len(claims), 1) - 0.5, -0.5)
    right.set(xlabel='RMSE ratio, first / second (< 1: the first is more accurate)',
              title=f'{a.condition}: ratios ({len(a.seeds)} seed(s), {a.samples} held-out)')
    right.grid(True, axis='x', which='both', alpha=0.25)
    handles = [left.plot([], [], LEVEL_MARKERS.get(lv.key, 'o'), color='0.4',
                         label=f'chattering {lv.text}')[0] for lv in levels]
    handles += [right.plot([], [], 'o', color=VERDICT_COLOURS[HOLDS], label='holds')[0],
                right.plot([], [], 'o', color=VERDICT_COLOURS[REFUTED], mec='k',
                           label='refuted (white cross)')[0],
                right.plot([], [], 'o', color=UNDECIDED_COLOUR, mfc='white',
                           label='not distinguishable at this budget')[0]]
    fig.legend(handles=handles, loc='lower center', ncol=3, fontsize=7.5, frameon=False)
    fig.tight_layout(rect=(0, (0.25 + 0.2 * ((len(handles) + 2) // 3)) / height, 1, 1))
    return save(fig, figures, f'tuning_{a.condition}_intervals', tight=False)
