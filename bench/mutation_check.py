"""Mutation check of the term tests (run by hand; not a test): apply each mutation to the law
and observer sources, run the two term-test files, restore the file, print KILLED/SURVIVED.

    .venv/bin/python bench/mutation_check.py

Every mutation must be KILLED (a changed sign, exponent, coefficient or dropped term fails).
"""

from __future__ import annotations

import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[1]
L = 'src/fara_controller/fara_controller/laws/'
O = 'src/fara_observer/fara_observer/observer/usosmdo.py'
MUTATIONS = [  # (what, file, original text, mutated text)
    ('fast: psi1 mu1 term sign', L + 'proposed.py',
     'qdd - a - b - r',
     'qdd + a - b - r'),
    ('fast: exponent mu1-1 -> mu1', L + 'proposed.py',
     'ae**mu1m1',
     'ae**mu1'),
    ('fast: guarded term x0.3', L + 'proposed.py',
     'b = c_b *',
     'b = 0.3 * c_b *'),
    ('fast: reach rho2 -> rho1', L + 'proposed.py',
     'asj**rho2',
     'asj**g.rho1'),
    ('fast: guard max -> |Y|', L + 'proposed.py',
     '(ay if ay >= eps else eps)',
     'ay'),
    ('fast: surface sign', L + 'proposed.py',
     'sj = ej + k1_inv',
     'sj = ej - k1_inv'),
    ('fast: Y unsigned', L + 'proposed.py',
     'psi1 * copysign(ae**mu1, ej)',
     'psi1 * ae**mu1'),
    ('fast: psi2^2 term dropped', L + 'proposed.py',
     '(1.0 + psi2_sq * asj**exp_r)',
     '1.0'),
    ('vector: psi1 mu1 term sign', L + 'proposed.py',
     'qdd_ref - t.a - t.b - t.r',
     'qdd_ref + t.a - t.b - t.r'),
    ('exponent mu1-1 -> mu1', L + 'proposed.py',
     'np.abs(e) ** (g.mu1 - 1.0)',
     'np.abs(e) ** g.mu1'),
    ('guarded term x0.3', L + 'proposed.py',
     'b = self._c_b *',
     'b = 0.3 * self._c_b *'),
    ('SMC drop -psi3 e_dot', L + 'smc.py',
     'qdd_ref - g.psi3 * e_dot - (',
     'qdd_ref - ('),
    ('NFTSMC coefficient inverted', L + 'nftsmc.py',
     '/ (g.psi4 * r)',
     '* (g.psi4 * r)'),
    ('tracking observer sign', L + 'tracking.py',
     'tau_raw + psi_hat_nm',
     'tau_raw - psi_hat_nm'),
    ('reach exponent rho2 -> rho1', L + 'proposed.py',
     'abs_s**g.rho2',
     'abs_s**g.rho1'),
    ('psi2^2 -> psi2', L + 'proposed.py',
     'self._psi2_sq = g.psi2**2',
     'self._psi2_sq = g.psi2'),
    ('reach exponent 2(1-rho2) -> (1-rho2)', L + 'proposed.py',
     'self._exp_r = 2.0 * (1.0 - g.rho2)',
     'self._exp_r = (1.0 - g.rho2)'),
    ('guard max -> plus', L + 'proposed.py',
     'np.maximum(abs_y, g.epsilon)',
     '(abs_y + g.epsilon)'),
    ('guard flag <= vs <: flag inverted', L + 'proposed.py',
     'guard = abs_y < g.epsilon',
     'guard = abs_y > g.epsilon'),
    ('surface coeff printed kappa1^-rho1', L + 'proposed.py',
     'g.kappa1 ** (-1.0 / g.rho1)',
     'g.kappa1 ** (-g.rho1)'),
    ('guarded coeff rho1 dropped', L + 'proposed.py',
     'self._c_b = g.rho1 * self._k1_pow',
     'self._c_b = self._k1_pow'),
    ('Y unsigned |e|^mu1', L + 'proposed.py',
     'g.psi1 * sig(e, g.mu1) + e_dot',
     'g.psi1 * np.abs(e) ** g.mu1 + e_dot'),
    ('SMC kappa4 sign term dropped', L + 'smc.py',
     ' + g.kappa4 * np.sign(s))',
     ')'),
    ('SMC surface psi3 -> kappa3', L + 'smc.py',
     's = e_dot + g.psi3 * e',
     's = e_dot + g.kappa3 * e'),
    ('NFTSMC exponent 2-q/p -> q/p-1', L + 'nftsmc.py',
     'sig(e_dot, 2.0 - r)',
     'sig(e_dot, r - 1.0)'),
    ('NFTSMC kappa5 s dropped', L + 'nftsmc.py',
     '(g.kappa5 * s + g.kappa6',
     '(g.kappa6'),
    ('saturation upper clip dropped', L + 'tracking.py',
     '(m if x > m else',
     '(x if x > m else'),
    ('observer Psi2 sign term sign', O,
     'p2 = 0.5 * sign_e',
     'p2 = -0.5 * sign_e'),
    ('observer Psi1 gamma dropped', O,
     '(1.0 + gamma * abs_e)',
     '(1.0 + abs_e)'),
    ('observer 3/2 gamma^2 -> gamma^2', O,
     'self._c_sq = 1.5 * self.gains.gamma**2',
     'self._c_sq = self.gains.gamma**2'),
    ('observer dynamics at sample k', O,
     'forward_dynamics(self._q, self._qd, tau_prev)',
     'forward_dynamics(q, qd, tau_prev)'),
    ('observer y3_hat dropped from y2_hat', O,
     '(acc + y3 + xi1 * p1)',
     '(acc + xi1 * p1)'),
    ('observer xi1 -> xi2', O,
     'xi1, k2 = g.xi1',
     'xi1, k2 = g.xi2'),
    ('observer sign(e) wrong', O,
     'sign_e = (ej > 0.0) - (ej < 0.0)',
     'sign_e = (ej >= 0.0) - (ej < 0.0)'),
    ('observer psi_hat sign', O,
     'np.array([-(row[0]',
     'np.array([(row[0]'),
]
TESTS = ['test/controller/test_law_terms.py', 'test/observer/test_usosmdo_terms.py']


def main() -> int:
    """Apply every mutation in turn; returns 1 if any survived."""
    survived = 0
    for name, f, old, new in MUTATIONS:
        p = ROOT / f
        src = p.read_text()
        if src.count(old) != 1:
            print(f'{name:42s} NOT APPLICABLE ({src.count(old)} matches)')
            continue
        p.write_text(src.replace(old, new))
        try:
            r = subprocess.run(['scripts/test', '-q', '-x', '-p', 'no:cacheprovider', *TESTS],
                               cwd=ROOT, capture_output=True, text=True)
            last = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else r.stderr[-200:]
            survived += r.returncode == 0
            print(f'{name:42s} {"KILLED" if r.returncode else "SURVIVED"}  {last}')
        finally:
            p.write_text(src)
    return 1 if survived else 0


if __name__ == '__main__':
    raise SystemExit(main())
