"""Where this implementation departs from the printed paper: one list, for the report.

Each entry names the module whose docstring carries the derivation: the deviations of the
laws are declared with each law (``LawSpec.deviations``), the others here. The table of
docs/paper.md says the same in prose; a test checks every entry's ``implemented`` text appears
there.
"""

from __future__ import annotations

from typing import NamedTuple

from fara_controller.laws import deviations as law_deviations


class Deviation(NamedTuple):
    where: str
    printed: str
    implemented: str
    why: str
    module: str


_OTHERS: tuple[Deviation, ...] = (
    Deviation('eq 9, observer', "y3_hat' = -xi2 Psi2(e)", "+xi2 Psi2(e)",
              "only then is the error system Lemma 3's; the printed sign diverges",
              'fara_observer.observer.usosmdo'),
    Deviation('eq 17, V^+', 'pseudo-inverse of V', 'M_c',
              'V = M_c^-1 is square and invertible; tau_ob = psi_hat in N m',
              'fara_controller.laws.torque'),
    Deviation('Table 1', 'centres of mass "x 10^-3" in mm', 'metres',
              'the only reading that fits 0.15-0.41 m links', 'fara_common urdf/fara_at2.urdf'),
    Deviation('Section 4', '"Euler ... ODE5 0.001 s"',
              '1 ms control period, zero-order-hold torque, RK4 plant',
              'a sound reading of an ambiguous sentence', 'fara_sim.plant.plant'),
    Deviation('Section 4', 'no initial state', 'q0 = (0.1, 0.1, 0.1) rad',
              'the reference starts at 0; an offset shows the reaching phase',
              'fara_sim.plant.config'),
    Deviation('Section 4', 'no torque limits', '300, 300, 150 N m',
              "Table 2's reaching gains ask for kN m from a 0.1 rad error",
              'fara_common urdf/fara_at2.urdf'),
    Deviation('Table 2', 'no SMC / NFTSMC gains', 'chosen, documented and swept',
              'docs/paper.md "Baseline gains", bench/sweep_baselines.py',
              'config/controller.yaml'),
)
DEVIATIONS: tuple[Deviation, ...] = (
    _OTHERS[:1] + tuple(Deviation(*d, module) for d, module in law_deviations()) + _OTHERS[1:])
"""The observer's, then each law's (in the laws' order), then the rest."""


def markdown() -> str:
    """The list as a Markdown table."""
    lines = ['| where | printed | implemented | why | see |', '|---|---|---|---|---|']
    for d in DEVIATIONS:
        cells = [d.where, f'`{d.printed}`', f'`{d.implemented}`', d.why, f'`{d.module}`']
        lines.append('| ' + ' | '.join(c.replace('|', '\\|') for c in cells) + ' |')
    return '\n'.join(lines)
