"""``fara study ablation``: what the ordering owes to the observer and to the model.

Only the proposed law gets the observer term in the paper. Here every law runs with and
without it (:class:`~fara_studies.variants.WithObserver` adds psi_hat to SMC and NFTSMC;
``use_observer: false`` removes it from the proposed law and the CTC PD), the CTC PD also with
the stiff gains kp = 2.5e5 1/s^2, kd = 1e3 1/s (the same near-deadbeat velocity gain the
proposed law's guard gives, K h ~ 1), and all of it on the exact model and with a 20 % mass
error on every link.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fara_controller.laws import LAWS
from fara_studies.common import (
    ALL_LAWS,
    Record,
    joints,
    new_figure,
    save,
    table,
    worst,
)
from fara_studies.run import RunSpec


def variants(law: str) -> list[tuple[str, bool, dict[str, Any]]]:
    """(label, observer term, controller overrides) of one law: with and without the observer
    (its configured variant first), and each extra gain set it declares for the ablation (with
    the observer)."""
    spec = LAWS[law]
    with_obs = (f'{law} + observer', True, {})
    without = (law, False, {'use_observer': False} if spec.uses_observer else {})
    out = [with_obs, without] if spec.uses_observer else [without, with_obs]
    for label, gains in spec.ablation.items():
        out.append((f'{law} {label} + observer', True,
                    {f'{law}.{name}': value for name, value in gains.items()}))
    return out


class AblationStudy:
    name = 'ablation'
    help = 'every law with and without the observer term, CTC PD baseline, exact and +20 % mass'
    default_duration_s = 10.0
    default_laws = ALL_LAWS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--mass-error', type=float, default=0.2, metavar='E',
                       help='relative mass/inertia error of every link in the second set '
                       '(default 0.2)')

    def specs(self, args: argparse.Namespace) -> list[RunSpec]:
        out: list[RunSpec] = []
        for mass in (0.0, args.mass_error):
            for law in args.laws:
                for label, obs, control in variants(law):
                    out.append(RunSpec(
                        self.name, len(out), law, args.duration,
                        settings={'variant': label, 'observer_term': obs,
                                  'mass_error': [mass] * 3},
                        plant={'mass_error': [mass] * 3}, control=control,
                        observer_term=obs and not LAWS[law].uses_observer))
        return out

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        lines = [
            'q0 = 0.1 rad, ideal sensing, the paper\'s friction and disturbance. "+ observer": '
            'the torque gets tau_ob = psi_hat (the proposed law\'s eq 17 term). Sorted by '
            'worst-joint RMSE within each model.',
            '',
        ]
        masses = sorted({r['mass_error'][0] for r in records})
        fig, axes = new_figure(len(masses), width=6.0)
        for col, mass in enumerate(masses):
            recs = sorted((r for r in records if r['mass_error'][0] == mass),
                          key=lambda r: worst(r['rmse_rad']) or np.inf)
            lines += [f'**mass_error = {mass:g} on every link**', '']
            lines.append(table(['variant', 'RMSE (rad)', 'chattering (N m)', 'converged'], [
                [r['variant'], joints(r['rmse_rad']), joints(r['chattering_nm']),
                 str(r['converged'])] for r in recs]))
            lines.append('')
            ax = axes[0][col]
            labels = [r['variant'] for r in recs]
            ax.barh(labels, [worst(r['rmse_rad']) or np.nan for r in recs],
                    color=['tab:green' if r['observer_term'] else '0.6' for r in recs])
            ax.set_xscale('log')
            ax.invert_yaxis()
            ax.set(xlabel='worst-joint RMSE (rad)', title=f'mass_error = {mass:g}')
            ax.grid(True, axis='x', which='both', alpha=0.3)
        from matplotlib.patches import Patch

        axes[0][-1].legend(handles=[Patch(color='tab:green', label='with the observer term'),
                                    Patch(color='0.6', label='without it')],
                           fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0))
        fig.suptitle('worst-joint RMSE of each variant over the RMSE window (log scale)')
        lines.append(save(fig, figures, 'ablation_rmse'))
        return '\n'.join(lines)
