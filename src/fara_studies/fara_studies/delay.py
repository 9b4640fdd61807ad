"""``fara study delay``: RMSE and chattering against the loop delay, and the realtime pairing.

Command delay d = 0 .. ``--max-delay`` samples: the plant holds tau_(k-d) over [t_k, t_(k+1)]
(the estimate is that of sample k, as in lockstep). ``realtime``: the pairing of the realtime
node suite, estimate of sample k-1 and command applied one sample late (d_e = d_c = 1, see
:mod:`fara_studies.closed_loop`).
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

MAX_DELAY_STEPS = 1000
"""Largest ``--max-delay`` (samples)."""


class DelayStudy:
    name = 'delay'
    help = 'RMSE and chattering against the loop delay (0-5 samples) and the realtime pairing'
    default_duration_s = 10.0
    default_laws = ALL_LAWS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument('--max-delay', type=int_in(0, MAX_DELAY_STEPS), default=5, metavar='D',
                       help=f'largest command delay in samples, 0 to {MAX_DELAY_STEPS} '
                       '(default 5)')

    def specs(self, args: argparse.Namespace) -> list[RunSpec]:
        out: list[RunSpec] = []
        for law in args.laws:
            for d in range(args.max_delay + 1):
                out.append(RunSpec(self.name, len(out), law, args.duration,
                                   settings={'pairing': 'lockstep', 'command_delay_steps': d,
                                             'estimate_delay_steps': 0},
                                   command_delay_steps=d))
            out.append(RunSpec(self.name, len(out), law, args.duration,
                               settings={'pairing': 'realtime', 'command_delay_steps': 1,
                                         'estimate_delay_steps': 1},
                               command_delay_steps=1, estimate_delay_steps=1))
        return out

    def report(self, records: Sequence[Record], args: argparse.Namespace,
               figures: Path) -> str:
        lines = [
            'q0 = 0.1 rad, ideal sensing, exact model. Delay d: the command computed at sample '
            'k is applied over [t_(k+d), t_(k+d+1)]; realtime: d_e = d_c = 1 (the node '
            "suite's realtime pairing). Not converged: max |e| > 1e-3 rad over the last second "
            'or a non-finite step.',
            '',
        ]
        rows = [[r['controller'], r['pairing'], r['command_delay_steps'],
                 r['estimate_delay_steps'], joints(r['rmse_rad']), joints(r['chattering_nm']),
                 str(r['converged'])] for r in records]
        lines.append(table(['law', 'pairing', 'command delay', 'estimate delay', 'RMSE (rad)',
                            'chattering (N m)', 'converged'], rows))
        fig, axes = new_figure(2)
        for law, recs in by_law(records).items():
            lock = [r for r in recs if r['pairing'] == 'lockstep']
            d = [r['command_delay_steps'] for r in lock]
            for ax, key in ((axes[0][0], 'rmse_rad'), (axes[0][1], 'chattering_nm')):
                ax.semilogy(d, [worst(r[key]) or np.nan for r in lock], '-o',
                            color=COLOURS.get(law), label=law)
                rt = [r for r in recs if r['pairing'] == 'realtime']
                if rt:
                    ax.semilogy([1], [worst(rt[0][key]) or np.nan], 's', mfc='none',
                                color=COLOURS.get(law))
        axes[0][0].set(xlabel='command delay (samples)', ylabel='worst-joint RMSE (rad)',
                       title='RMSE vs delay (squares: realtime pairing)')
        axes[0][1].set(xlabel='command delay (samples)', ylabel='worst-joint chattering (N m)',
                       title='chattering vs delay')
        for ax in axes[0]:
            ax.grid(True, which='both', alpha=0.3)
            ax.legend(fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0))
        lines += ['', save(fig, figures, 'delay')]
        return '\n'.join(lines)
