"""``fara study sensing``: encoders, measurement noise, and which velocity the controller gets.

Three sweeps, every law, q0 = 0.1 rad, exact model:

- ``bits``: encoder resolution ``--bits`` (bits per revolution), velocity by backward
  difference, beside ideal sensing (the paper's assumption);
- ``noise``: Gaussian position noise of standard deviation ``--noise`` (rad, seeded per run),
  no quantisation, velocity by backward difference;
- ``velocity``: at ``--velocity-bits``, the controller gets the observer's y2_hat instead of
  the differenced velocity (the observer itself still takes the differenced one).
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
    int_in,
    joints,
    new_figure,
    save,
    table,
    worst,
)
from fara_studies.run import RunSpec
from fara_studies.settling import q0_grid


def int_list(text: str) -> list[int]:
    try:
        return [int(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected integers like 14,16, got {text!r}') \
            from None


class SensingStudy:
    name = 'sensing'
    help = 'encoder bits, measurement noise, differenced velocity vs the observer y2_hat'
    default_duration_s = 10.0
    default_laws = ALL_LAWS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--bits', type=int_list, default=[14, 16, 18, 20, 22, 24],
                       metavar='B1,B2,...', help='encoder resolutions (default 14..24 by 2)')
        p.add_argument('--noise', type=q0_grid, default=[1e-7, 1e-6, 1e-5],
                       metavar='S1,S2,...',
                       help='position noise std devs in rad (default 1e-7,1e-6,1e-5)')
        p.add_argument('--velocity-bits', type=int_list, default=[16, 20, 24],
                       metavar='B1,B2,...',
                       help='resolutions of the velocity-source sweep (default 16,20,24)')
        p.add_argument('--seed', type=int_in(0), default=0,
                       help='base seed of the noise, an integer >= 0 (default 0)')

    def specs(self, args: argparse.Namespace) -> list[RunSpec]:
        out: list[RunSpec] = []

        def add(law: str, sweep: str, bits: int, noise: float, velocity: str) -> None:
            out.append(RunSpec(
                self.name, len(out), law, args.duration,
                settings={'sweep': sweep, 'encoder_bits': bits, 'noise_rad': noise,
                          'velocity': velocity},
                plant={'encoder_bits': bits}, noise_rad=noise, velocity=velocity,
                seed=args.seed * 1000 + len(out)))

        for law in args.laws:
            for bits in [0, *args.bits]:
                add(law, 'bits', bits, 0.0, 'measured')
            for noise in args.noise:
                add(law, 'noise', 0, noise, 'measured')
            for bits in args.velocity_bits:
                add(law, 'velocity', bits, 0.0, 'observer')
        return out

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        lines = [
            'q0 = 0.1 rad, exact model, the paper\'s friction and disturbance. encoder_bits 0 '
            '= ideal sensing (q, qd exact). velocity "measured": backward difference of the '
            'measured position (ideal: exact); "observer": y2_hat of the USOSMDO.',
            '',
        ]
        rows = [[r['controller'], r['sweep'], r['encoder_bits'] or 'ideal',
                 r['noise_rad'] or '-', r['velocity'], joints(r['rmse_rad']),
                 joints(r['chattering_nm']), str(r['converged'])] for r in records]
        lines.append(table(['law', 'sweep', 'encoder bits', 'noise (rad)', 'velocity',
                            'RMSE (rad)', 'chattering (N m)', 'converged'], rows))
        fig, axes = new_figure(2)
        for law, recs in by_law(records).items():
            c = COLOURS.get(law)
            for sweep, style in (('bits', '-o'), ('velocity', '--s')):
                rs = [r for r in recs if r['sweep'] == sweep and r['encoder_bits']]
                if rs:
                    axes[0][0].semilogy([r['encoder_bits'] for r in rs],
                                        [worst(r['rmse_rad']) or np.nan for r in rs], style,
                                        color=c, label=f'{law} ({"y2_hat" if sweep == "velocity" else "differenced"})')  # noqa: E501
            ideal = [r for r in recs if r['sweep'] == 'bits' and not r['encoder_bits']]
            if ideal:
                axes[0][0].axhline(worst(ideal[0]['rmse_rad']) or np.nan, color=c, ls=':')
            rs = [r for r in recs if r['sweep'] == 'noise']
            if rs:
                axes[0][1].loglog([r['noise_rad'] for r in rs],
                                  [worst(r['rmse_rad']) or np.nan for r in rs], '-o', color=c,
                                  label=law)
        axes[0][0].set(xlabel='encoder bits per revolution', ylabel='worst-joint RMSE (rad)',
                       title='encoders (dotted: ideal sensing)')
        axes[0][1].set(xlabel='position noise std (rad)', ylabel='worst-joint RMSE (rad)',
                       title='measurement noise, differenced velocity')
        for ax in axes[0]:
            ax.grid(True, which='both', alpha=0.3)
            ax.legend(fontsize=7, loc='upper left', bbox_to_anchor=(1.01, 1.0))
        lines += ['', save(fig, figures, 'sensing')]
        return '\n'.join(lines)
