"""``fara study epsilon``: the proposed law's accuracy against its guard epsilon and the period.

In steady state ``|Y| < epsilon`` on every step, so the guarded term of eq 17 is the velocity
gain ``K = rho1 kappa1^(1/rho1) epsilon^(1-1/rho1)`` (1/s) on e_dot; explicit sampling at
period h is stable only for about ``K h < 2``. Neither epsilon nor h is a paper parameter.
Runs: the proposed law over ``--epsilons`` at h = 1 ms, and every law of ``--controllers`` over
``--periods`` at the configured epsilon.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from fara_studies.common import (
    ALL_LAWS,
    COLOURS,
    Record,
    by_law,
    fmt,
    joints,
    new_figure,
    save,
    table,
    worst,
)
from fara_studies.run import RunSpec
from fara_studies.settling import q0_grid


class EpsilonStudy:
    name = 'epsilon'
    help = "RMSE and chattering against the proposed law's guard epsilon and the control period"
    default_duration_s = 10.0
    default_laws = ALL_LAWS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--epsilons', type=q0_grid, metavar='E1,E2,...',
                       default=[2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3],
                       help='guard values (rad/s) for the proposed law at h = 1 ms (default '
                       '2e-5,5e-5,1e-4,2e-4,5e-4,1e-3,2e-3,5e-3)')
        p.add_argument('--periods', type=q0_grid, metavar='H1,H2,...',
                       default=[2e-3, 1e-3, 5e-4, 2.5e-4],
                       help='control periods (s) for every law at the configured epsilon (default '
                       '2e-3,1e-3,5e-4,2.5e-4)')

    def specs(self, args: argparse.Namespace) -> list[RunSpec]:
        out: list[RunSpec] = []
        for eps in args.epsilons:
            out.append(RunSpec(self.name, len(out), 'proposed', args.duration,
                               settings={'sweep': 'epsilon', 'epsilon_rad_s': eps,
                                         'dt_s': 1e-3},
                               control={'proposed.epsilon': eps}))
        for h in args.periods:
            for law in args.laws:
                out.append(RunSpec(self.name, len(out), law, args.duration,
                                   settings={'sweep': 'period', 'dt_s': h},
                                   plant={'dt_s': h}))
        return out

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        eps_runs = [r for r in records if r['sweep'] == 'epsilon']
        per_runs = [r for r in records if r['sweep'] == 'period']
        lines = [
            'Ideal sensing, exact model, q0 = 0.1 rad. K h = rho1 kappa1^(1/rho1) '
            'epsilon^(1-1/rho1) h is the guarded term as a discrete velocity gain (explicit '
            'sampling needs about K h < 2); the guard fraction is over the RMSE window.',
            '', '**Proposed law against epsilon (h = 1 ms)**', '',
        ]
        rows = [[fmt(r['epsilon_rad_s']), fmt(r['guard_velocity_gain_h']),
                 joints(r['rmse_rad']), joints(r['chattering_nm']),
                 joints(r['guard_active_fraction_window'], '.3f'), str(r['converged'])]
                for r in eps_runs]
        lines.append(table(['epsilon (rad/s)', 'K h', 'RMSE (rad)', 'chattering (N m)',
                            'guard active in window', 'converged'], rows))
        lines += ['', '**Every law against the control period h**', '']
        rows = [[r['controller'], fmt(r['dt_s']), fmt(r.get('guard_velocity_gain_h')),
                 joints(r['rmse_rad']), joints(r['chattering_nm']), str(r['converged'])]
                for r in per_runs]
        lines.append(table(['law', 'h (s)', 'K h', 'RMSE (rad)', 'chattering (N m)',
                            'converged'], rows))
        fig, axes = new_figure(3, width=5.0)
        if eps_runs:
            eps = [r['epsilon_rad_s'] for r in eps_runs]
            axes[0][0].loglog(eps, [worst(r['rmse_rad']) or np.nan for r in eps_runs], '-o',
                              color=COLOURS['proposed'])
            axes[0][1].loglog(eps, [worst(r['chattering_nm']) or np.nan for r in eps_runs],
                              '-o', color=COLOURS['proposed'])
            kh = np.array([r['guard_velocity_gain_h'] for r in eps_runs])
            unstable = [e for e, k in zip(eps, kh) if k >= 2.0]
            for ax in axes[0][:2]:
                if unstable:
                    ax.axvspan(min(eps) / 1.2, max(unstable), color='0.85',
                               label='K h >= 2: beyond the\nsampling limit of the guard')
                    ax.legend(fontsize=8, loc='upper center', bbox_to_anchor=(0.5, -0.18))
                ax.set_xlabel('epsilon (rad/s)')
                ax.grid(True, which='both', alpha=0.3)
            axes[0][0].set(ylabel='worst-joint RMSE (rad)', title='proposed: RMSE vs epsilon')
            axes[0][1].set(ylabel='worst-joint chattering (N m)',
                           title='proposed: chattering vs epsilon')
        for law, recs in by_law(per_runs).items():
            axes[0][2].loglog([r['dt_s'] for r in recs],
                              [worst(r['rmse_rad']) or np.nan for r in recs], '-o',
                              color=COLOURS.get(law), label=law)
        axes[0][2].set(xlabel='control period h (s)', ylabel='worst-joint RMSE (rad)',
                       title='RMSE vs control period')
        axes[0][2].grid(True, which='both', alpha=0.3)
        axes[0][2].legend(fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0))
        from matplotlib.ticker import NullFormatter

        axes[0][2].xaxis.set_minor_formatter(NullFormatter())  # 3e-4, 4e-4 ... overlapped
        lines += ['', save(fig, figures, 'epsilon_period')]
        return '\n'.join(lines)
