"""The tuning study's figure: one per condition, searched fronts beside held-out fronts.

Both panels: chattering (x) against worst-joint RMSE (y), log axes; a law's colour is the
suite's (``COLOURS``) and its front marker its own (:data:`MARKERS`); solid line and filled
markers with the observer term, dashed and hollow without. Left: every converged search
evaluation (small faint dots) and each search's front; the reference (configured gains on the
nominal sample): a star for the paper's printed gains (proposed, Table 2), a diamond for our
defaults, filled with the observer term, hollow without, a black cross on it if the run did
not converge. Right: the re-evaluated front points, as the mean over the held-out samples (a
cross: not every held-out run converged), each variant's held-out front, and the references'
held-out means. The axes span the fronts and references of both panels (the clouds may run
off them), so the panels compare directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fara_bringup.study.common import COLOURS, new_figure, save
from fara_bringup.study.tuning.analysis import SearchResult

MARKERS = {'proposed': 'o', 'smc': 's', 'nftsmc': '^', 'ctc': 'v'}
"""Front markers per law, so that fronts that overlap stay apart."""


def _style(s: SearchResult) -> dict[str, object]:
    colour = COLOURS.get(s.variant.law, 'k')
    return {'color': colour, 'ls': '-' if s.variant.observer else '--',
            'mfc': colour if s.variant.observer else 'white', 'mec': colour,
            'marker': MARKERS.get(s.variant.law, 'o')}


def _limits(values: Sequence[float]) -> tuple[float, float]:
    v = np.array([x for x in values if x is not None and np.isfinite(x) and x > 0])
    if v.size == 0:
        return (1e-3, 1.0)
    lo, hi = np.log10(v.min()), np.log10(v.max())
    pad = max(0.25, 0.08 * (hi - lo))
    return (10 ** (lo - pad), 10 ** (hi + pad))


def _ref_marker(s: SearchResult) -> str:
    return '*' if s.variant.law == 'proposed' else 'D'


def _reference(ax: object, s: SearchResult, x: float, y: float, converged: bool) -> None:
    """The configured gains' marker: filled with the observer term, hollow without; a black
    cross on it if a run did not converge."""
    colour = COLOURS.get(s.variant.law, 'k')
    if s.variant.observer:
        kw = {'color': colour, 'mec': 'k', 'mew': 0.8}
    else:
        kw = {'color': colour, 'mfc': 'white', 'mec': colour, 'mew': 1.8}
    ax.plot([x], [y], _ref_marker(s), ms=12 if s.variant.law == 'proposed' else 9, zorder=5,
            **kw)
    if not converged:
        ax.plot([x], [y], 'x', ms=7, color='k', mew=1.4, zorder=6)


def front_figure(results: Sequence[SearchResult], condition: str, figures: Path) -> str:
    """Draw the condition's figure; returns its markdown image line."""
    fig, axes = new_figure(2, width=6.2, height=5.4)
    left, right = axes[0]
    xs: list[float] = []
    ys: list[float] = []
    handles = []
    for s in results:
        st = _style(s)
        cloud = [r for r in s.evaluations if r['converged']]
        if cloud:
            left.scatter([r['chattering_worst_nm'] for r in cloud],
                         [r['rmse_worst_rad'] for r in cloud], s=7, color=st['color'],
                         alpha=0.3, linewidths=0)
        if s.front:
            x = [r['chattering_worst_nm'] for r in s.front]
            y = [r['rmse_worst_rad'] for r in s.front]
            (h,) = left.plot(x, y, marker=st['marker'], ms=4.5, lw=1.2, color=st['color'],
                             ls=st['ls'],
                             mfc=st['mfc'], mec=st['mec'],
                             label=f'{s.variant.label} ({len(s.front)} front / '
                             f'{s.converged} converged of {len(s.evaluations)})')
            handles.append(h)
            xs += x
            ys += y
        else:
            (h,) = left.plot([], [], color=st['color'], ls=st['ls'], marker=st['marker'],
                             mfc=st['mfc'], mec=st['mec'],
                             label=f'{s.variant.label} (nothing converged of '
                             f'{len(s.evaluations)})')
            handles.append(h)
        held = [p for p in s.held_front]
        if held:
            x = [p.chattering for p in held]
            y = [p.rmse for p in held]
            right.plot(x, y, marker=st['marker'], ms=4.5, lw=1.2, color=st['color'],
                       ls=st['ls'], mfc=st['mfc'], mec=st['mec'])
            xs += x
            ys += y
        shaky = [p for p in s.points if not p.ok and p.rmse is not None
                 and p.chattering is not None]
        if shaky:
            right.scatter([p.chattering for p in shaky], [p.rmse for p in shaky], marker='x',
                          s=18, color=st['color'], linewidths=1.0)
        ref = s.reference
        if ref is not None and ref['rmse_worst_rad'] and ref['chattering_worst_nm']:
            _reference(left, s, ref['chattering_worst_nm'], ref['rmse_worst_rad'],
                       ref['converged'])
            xs.append(ref['chattering_worst_nm'])
            ys.append(ref['rmse_worst_rad'])
        rh = s.reference_held
        if rh is not None and rh.rmse is not None and rh.chattering is not None:
            _reference(right, s, rh.chattering, rh.rmse, rh.ok)
            xs.append(rh.chattering)
            ys.append(rh.rmse)
    xlim, ylim = _limits(xs), _limits(ys)
    for ax, title in ((left, f'{condition}: searched (each run on its own sample)'),
                      (right, f'{condition}: held-out mean of the front points')):
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set(xlabel='chattering: worst-joint mean |tau_k - tau_(k-1)| (N m per step)',
               ylabel='worst-joint RMSE, eq 31 (rad)', title=title)
        ax.grid(True, which='both', alpha=0.25)
    markers = [
        left.plot([], [], '*', ms=12, color='0.6', mec='k', label="the paper's gains "
                  '(proposed, Table 2), filled: with the observer, hollow: without')[0],
        left.plot([], [], 'D', ms=9, color='0.6', mec='k', label='our defaults (SMC, NFTSMC, '
                  'the PD), filled/hollow likewise')[0],
        left.plot([], [], 'x', color='k', mew=1.4, label='not every run converged (held-out '
                  'point or configured gains)')[0],
    ]
    fig.legend(handles=handles + markers, loc='lower center', ncol=2, fontsize=7.5,
               frameon=False)
    fig.tight_layout(rect=(0, 0.05 + 0.028 * ((len(handles) + len(markers) + 1) // 2), 1, 1))
    return save(fig, figures, f'tuning_{condition}', tight=False)
