"""``fara study robustness``: seeded Monte Carlo over the model error and the uncertainty.

Sample i (i = 0 .. runs-1) draws, from ``numpy.random.default_rng([seed, i])``, per joint:

    mass_error               U(-0.3, 0.3)        (relative mass and inertia of each true link)
    coulomb_nm               U(0, 0.5) N m        (paper: 0.1)
    viscous_nms              U(0, 5) N m s/rad    (paper: 2)
    disturbance_amplitude_nm (4, 5, 6) U(0, 2) N m (paper: the factor 1)

and every law runs on the same sample (paired comparison). The drawn values are part of the
run's spec, so the record is reproducible wherever the run executes.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fara_controller.laws import PAPER_LAWS as PAPER_ORDER
from fara_studies.common import (
    COLOURS,
    LAW_NAMES,
    PAPER_LAWS,
    Record,
    by_law,
    fmt,
    int_in,
    new_figure,
    save,
    table,
    worst,
)
from fara_studies.metrics import CONVERGED_RAD
from fara_studies.run import RunSpec

RANGES = {
    'mass_error': (-0.3, 0.3),
    'coulomb_nm': (0.0, 0.5),
    'viscous_nms': (0.0, 5.0),
    'disturbance_scale': (0.0, 2.0),
}
PAPER_DISTURBANCE_NM = (4.0, 5.0, 6.0)
MAX_SAMPLES = 10_000
"""Largest ``--runs`` (each sample is one run per law)."""


def draw(seed: int, i: int) -> dict[str, list[float]]:
    """The plant overrides of sample ``i`` (see the module docstring)."""
    rng = np.random.default_rng([seed, i])

    def u(name: str) -> list[float]:
        lo, hi = RANGES[name]
        return [float(v) for v in rng.uniform(lo, hi, 3)]

    mass, fc, fv, scale = u('mass_error'), u('coulomb_nm'), u('viscous_nms'), \
        u('disturbance_scale')
    return {'mass_error': mass, 'coulomb_nm': fc, 'viscous_nms': fv,
            'disturbance_amplitude_nm': [a * k for a, k in zip(PAPER_DISTURBANCE_NM, scale)]}


def quantiles(values: Sequence[float]) -> tuple[float, float, float, float]:
    arr = np.asarray(values, dtype=float)
    return (float(np.median(arr)), float(np.quantile(arr, 0.9)), float(arr.min()),
            float(arr.max()))


class RobustnessStudy:
    name = 'robustness'
    help = 'seeded Monte Carlo over mass error, friction and disturbance amplitude'
    default_duration_s = 10.0
    default_laws = PAPER_LAWS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--runs', type=int_in(1, MAX_SAMPLES), default=100, metavar='N',
                       help=f'samples, 1 to {MAX_SAMPLES} (each run by every law; default 100)')
        p.add_argument('--seed', type=int_in(0), default=0,
                       help='base seed, an integer >= 0 (default 0)')

    def specs(self, args: argparse.Namespace) -> list[RunSpec]:
        out = []
        for i in range(args.runs):
            plant = draw(args.seed, i)
            for law in args.laws:
                out.append(RunSpec(self.name, len(out), law, args.duration,
                                   settings={'sample': i, **plant}, plant=plant,
                                   seed=args.seed))
        return out

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        laws = by_law(records)
        lines = [
            f'{args.runs} samples (seed {args.seed}), each run by every law: per joint '
            'mass_error ~ U(-0.3, 0.3), Coulomb ~ U(0, 0.5) N m, viscous ~ U(0, 5) N m s/rad, '
            'disturbance amplitude (4, 5, 6) x U(0, 2) N m; q0 = 0.1 rad, ideal sensing. '
            f'Converged: every step finite and max |e| <= {CONVERGED_RAD:g} rad over the last '
            'second. RMSE and chattering: worst joint of each run.',
            '',
        ]
        rows = []
        for law, recs in laws.items():
            rm = [worst(r['rmse_rad']) or np.inf for r in recs]
            ch = [worst(r['chattering_nm']) or np.inf for r in recs]
            q_rm, q_ch = quantiles(rm), quantiles(ch)
            conv = sum(bool(r['converged']) for r in recs)
            rows.append([law, len(recs), f'{conv} of {len(recs)}', fmt(q_rm[0]), fmt(q_rm[1]),
                         f'{fmt(q_rm[2])} .. {fmt(q_rm[3])}', fmt(q_ch[0]), fmt(q_ch[1])])
        lines.append(table(['law', 'runs', 'converged', 'RMSE median (rad)', 'RMSE p90 (rad)',
                            'RMSE range (rad)', 'chattering median (N m)',
                            'chattering p90 (N m)'], rows))
        order = [law for law in PAPER_ORDER if law in laws]  # Table 3's, largest RMSE first
        if len(order) == len(PAPER_ORDER) > 1:
            per_sample: dict[int, dict[str, float]] = {}
            for r in records:
                per_sample.setdefault(r['sample'], {})[r['controller']] = \
                    worst(r['rmse_rad']) or np.inf
            full = [v for v in per_sample.values() if all(k in v for k in order)]
            held = sum(all(v[a] > v[b] for a, b in zip(order, order[1:])) for v in full)
            text = ' > '.join(LAW_NAMES[law] for law in order)
            lines += ['', f'Table 3 ordering ({text}, worst-joint RMSE) holds '
                      f'on {held} of the {len(full)} samples.']
        from matplotlib.ticker import MaxNLocator

        fig, axes = new_figure(2)
        fig.suptitle(f'{args.runs} sampled plants, each run by every law: distribution of '
                     'the worst joint')
        for ax, key, label in ((axes[0][0], 'rmse_rad', 'worst-joint RMSE (rad)'),
                               (axes[0][1], 'chattering_nm', 'worst-joint chattering (N m)')):
            data = [[worst(r[key]) or np.nan for r in laws[law]] for law in laws]
            bins = np.logspace(np.log10(np.nanmin([np.nanmin(d) for d in data]) / 1.5),
                               np.log10(np.nanmax([np.nanmax(d) for d in data]) * 1.5), 40)
            for law, d in zip(laws, data):  # filled, and outlined so overlaps stay visible
                ax.hist(d, bins=bins, alpha=0.35, color=COLOURS.get(law))
                ax.hist(d, bins=bins, histtype='step', lw=1.4, color=COLOURS.get(law),
                        label=law)
            ax.set_xscale('log')
            ax.set(xlabel=label, ylabel='runs (count)', title=label.replace('worst-joint ', ''))
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # a count has no 0.5
        axes[0][1].legend(fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0))
        for ax in axes[0]:
            ax.grid(True, alpha=0.3)
        lines += ['', save(fig, figures, 'robustness_distributions')]
        return '\n'.join(lines)
