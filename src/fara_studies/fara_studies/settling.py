"""``fara study settling``: is the convergence fixed-time? Settling and reaching against e0.

Each law from ``q0 = (a, a, a)`` rad for every ``a`` of ``--q0-grid`` (the reference starts at
0 rad, so ``|e0| = a``). Per run: the settling time to 1e-3, 1e-4 and 1e-5 rad, the reaching
time of ``|s|``, and for the proposed law eq 27's reaching prediction and bound, eq 14's
settling prediction and the paper's fixed-time bound T_max (see
:mod:`fara_studies.metrics`).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import math
from pathlib import Path

import numpy as np

from fara_studies.common import (
    ALL_LAWS,
    COLOURS,
    Record,
    by_law,
    fmt,
    new_figure,
    save,
    table,
    worst,
)
from fara_studies.metrics import tol_key
from fara_studies.run import RunSpec


def q0_grid(text: str) -> list[float]:
    """``'0.01,0.1,1'`` -> positive floats (argparse type)."""
    try:
        values = [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected numbers like 0.01,0.1,1, got {text!r}') \
            from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f'expected positive numbers, got {text!r}')
    return values


def slope(x: Sequence[float], y: Sequence[float | None]) -> float | None:
    """Least-squares slope of log y against log x (None with fewer than two points)."""
    pts = [(math.log(a), math.log(b)) for a, b in zip(x, y) if b is not None and b > 0]
    if len(pts) < 2:
        return None
    arr = np.array(pts)
    return float(np.polyfit(arr[:, 0], arr[:, 1], 1)[0])


class SettlingStudy:
    name = 'settling'
    help = 'settling and reaching time against the initial error (fixed-time claim)'
    default_duration_s = 10.0
    default_laws = ALL_LAWS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--q0-grid', type=q0_grid, default=[0.01, 0.03, 0.1, 0.3, 1.0],
                       metavar='A,B,...', help='initial errors a (rad), each run from q0 = '
                       '(a, a, a) (default 0.01,0.03,0.1,0.3,1)')

    def specs(self, args: argparse.Namespace) -> list[RunSpec]:
        out = []
        for a in args.q0_grid:
            for law in args.laws:
                out.append(RunSpec(self.name, len(out), law, args.duration,
                                   settings={'q0_rad': [a, a, a]}, plant={'q0_rad': [a, a, a]}))
        return out

    @staticmethod
    def _proposed_summary(prop: Sequence[Record]) -> str:
        r0 = prop[0]
        e0 = [r['q0_rad'][0] for r in prop]
        settle = [worst(r['settling_time_s'][tol_key(1e-3)]) for r in prop]
        eq14 = [worst(r['eq14_settling_time_s'][tol_key(1e-3)]) for r in prop]
        reach = [worst(r['reaching_time_s']) for r in prop]
        eq27 = [worst(r['eq27_reaching_time_s']) for r in prop]
        ratio = [a / b for a, b in zip(reach, eq27) if a is not None and b]
        worst_reach = max((v for v in reach if v is not None), default=None)
        over_tmax = None if worst_reach is None else worst_reach / r0['eq27_t_max_s']
        longest = None if None in settle else max(settle)  # type: ignore[type-var]
        below = (': the bound is never approached, so the fixed-time property (a bound that '
                 'holds whatever e0) is not exercised at these e0'
                 if longest is not None and longest < 0.1 * r0['paper_t_max_s'] else '')
        return (
            f"Proposed law: paper T_max (eq 14, Lemma 2) = {r0['paper_t_max_s']:.3g} s; eq 27 "
            f"T_max = {r0['eq27_t_max_s'] * 1e3:.3g} ms. Settling time to 1e-3 rad grows with "
            f"|e0| as |e0|^{fmt(slope(e0, settle), '.2f')} (log-log slope over the grid; eq 14 "
            f"predicts {fmt(slope(e0, eq14), '.2f')}). Longest settling time: "
            f"{fmt(longest)} s = {fmt(None if longest is None else longest / r0['paper_t_max_s'])}"
            f" x T_max{below}. "
            f"Measured reaching time / eq 27 prediction: {fmt(min(ratio, default=None))} .. "
            f"{fmt(max(ratio, default=None))}; the longest reaching time is "
            f"{fmt(over_tmax)}x eq 27's T_max."
        )

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        laws = by_law(records)
        lines = [
            'Each law from q0 = (a, a, a) rad, reference of eq 28 from 0 rad, ideal sensing, '
            'exact rigid-body model (mass_error = 0). Settling time: the time after which |e| '
            'stays below the tolerance (worst joint); reaching time: the first time |s| <= 1e-3 '
            '|s(0)| (worst joint). For the proposed law, eq 27 predicts the reaching time from '
            's(0) and bounds it by T_max = pi / (2 kappa2 psi2 (1 - rho2)); eq 14 gives the '
            'time the sliding motion needs from |e0| to each tolerance; the paper bounds the '
            'sliding phase by T_max = 1/(psi1 (mu1 - 1)) + 1/(kappa1 (1 - rho1)).',
            '',
        ]
        rows = []
        for law, recs in laws.items():
            for r in recs:
                st = r['settling_time_s']
                rows.append([law, fmt(r['q0_rad'][0]), fmt(worst(st[tol_key(1e-3)])),
                             fmt(worst(st[tol_key(1e-4)])), fmt(worst(st[tol_key(1e-5)])),
                             fmt(worst(r['reaching_time_s'])),
                             fmt(worst(r.get('eq27_reaching_time_s'))),
                             fmt(worst((r.get('eq14_settling_time_s') or {}).get(tol_key(1e-3)))),
                             fmt(worst(r['rmse_rad']))])
        lines.append(table(['law', '\\|e0\\| (rad)', 'settle 1e-3 (s)', 'settle 1e-4 (s)',
                            'settle 1e-5 (s)', 'reach \\|s\\| (s)', 'eq 27 reach (s)',
                            'eq 14 settle 1e-3 (s)', 'worst RMSE (rad)'], rows))
        prop = laws.get('proposed', [])
        if prop:
            lines += ['', self._proposed_summary(prop)]
        fig, axes = new_figure(2)
        for law, recs in laws.items():
            e0 = [r['q0_rad'][0] for r in recs]
            for ax, key, style in ((axes[0][0], 'settling', '-o'), (axes[0][1], 'reach', '-o')):
                if key == 'settling':
                    y = [worst(r['settling_time_s'][tol_key(1e-3)]) for r in recs]
                else:
                    y = [worst(r['reaching_time_s']) for r in recs]
                pts = [(a, b) for a, b in zip(e0, y) if b is not None and b > 0]
                if pts:
                    ax.loglog(*zip(*pts), style, color=COLOURS.get(law), label=law)
            if law == 'proposed':
                eq14 = [worst(r['eq14_settling_time_s'][tol_key(1e-3)]) for r in recs]
                pts = [(a, b) for a, b in zip(e0, eq14) if b]
                if pts:
                    axes[0][0].loglog(*zip(*pts), 'k--', label='eq 14 (proposed)')
                axes[0][0].axhline(recs[0]['paper_t_max_s'], color='k', ls=':',
                                   label='paper T_max (eq 14)')
                eq27 = [worst(r['eq27_reaching_time_s']) for r in recs]
                axes[0][1].loglog(e0, eq27, 'k--', label='eq 27 (proposed)')
                axes[0][1].axhline(recs[0]['eq27_t_max_s'], color='k', ls=':',
                                   label='eq 27 T_max')
        axes[0][0].set(xlabel='|e0| (rad)', ylabel='settling time to 1e-3 rad (s)',
                       title='settling time against |e0| (worst joint)')
        axes[0][1].set(xlabel='|e0| (rad)', ylabel='reaching time of |s| (s)',
                       title='reaching |s| <= 1e-3 |s(0)| (worst joint)')
        for ax in axes[0]:
            ax.grid(True, which='both', alpha=0.3)
            ax.legend(fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0))
        lines += ['', save(fig, figures, 'settling_time')]
        return '\n'.join(lines)
