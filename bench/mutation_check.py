"""Mutation check of the equation tests (run by hand; not a test): apply each mutation to the
kernel's sources, run the equation tests, restore the file, print KILLED/SURVIVED.

    .venv/bin/python bench/mutation_check.py [--only SUBSTRING]

Every mutation must be KILLED (a changed sign, exponent, coefficient or dropped term fails).
The mutated kernels compile into a cache directory of this run (NUMBA_CACHE_DIR in a temporary
directory; the digest of fara_common.compiled changes with every mutation anyway), so each
mutation costs a compile (~20-40 s here) and the user's cache is untouched.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
L = 'src/fara_controller/fara_controller/laws/'
O = 'src/fara_observer/fara_observer/observer/usosmdo.py'
P = 'src/fara_sim/fara_sim/plant/step.py'
D = 'src/fara_common/fara_common/model/dynamics.py'
R = 'src/fara_common/fara_common/trajectory.py'
MUTATIONS = [  # (what, file, original text, mutated text)
    ('proposed: psi1 mu1 term sign', L + 'proposed.py',
     'v[j] = qdd_ref[j] - a - b - r', 'v[j] = qdd_ref[j] + a - b - r'),
    ('proposed: exponent mu1-1 -> mu1', L + 'proposed.py',
     'ae ** (mu1 - 1.0)', 'ae ** mu1'),
    ('proposed: guarded term x0.3', L + 'proposed.py',
     'b = rho1 * kappa1', 'b = 0.3 * rho1 * kappa1'),
    ('proposed: guarded coeff rho1 dropped', L + 'proposed.py',
     'b = rho1 * kappa1', 'b = kappa1'),
    ('proposed: guarded exponent inverted', L + 'proposed.py',
     '** (1.0 - 1.0 / rho1) * e_dot', '** (1.0 / rho1 - 1.0) * e_dot'),
    ('proposed: reach rho2 -> rho1', L + 'proposed.py',
     'copysign(a_s**rho2, s)', 'copysign(a_s**rho1, s)'),
    ('proposed: guard max -> |Y|', L + 'proposed.py',
     '(ay if ay >= eps else eps)', 'ay'),
    ('proposed: guard max -> plus', L + 'proposed.py',
     '(ay if ay >= eps else eps)', '(ay + eps)'),
    ('proposed: guard flag inverted', L + 'proposed.py',
     'guard = ay < eps', 'guard = ay > eps'),
    ('proposed: surface sign', L + 'proposed.py',
     's = e + kappa1', 's = e - kappa1'),
    ('proposed: surface coeff printed kappa1^-rho1', L + 'proposed.py',
     'kappa1 ** (-1.0 / rho1)', 'kappa1 ** (-rho1)'),
    ('proposed: Y unsigned', L + 'proposed.py',
     'psi1 * copysign(ae**mu1, e)', 'psi1 * ae**mu1'),
    ('proposed: psi2^2 term dropped', L + 'proposed.py',
     '(1.0 + psi2 * psi2 * a_s ** (2.0 * (1.0 - rho2)))', '1.0'),
    ('proposed: psi2^2 -> psi2', L + 'proposed.py',
     'psi2 * psi2 * a_s', 'psi2 * a_s'),
    ('proposed: reach exponent 2(1-rho2) -> (1-rho2)', L + 'proposed.py',
     'a_s ** (2.0 * (1.0 - rho2))', 'a_s ** (1.0 - rho2)'),
    ('SMC: -psi3 e_dot dropped', L + 'smc.py',
     'qdd_ref[j] - psi3 * e_dot[j] - (', 'qdd_ref[j] - ('),
    ('SMC: kappa4 sign term dropped', L + 'smc.py',
     ' + kappa4 * sign(s_j))', ')'),
    ('SMC: surface psi3 -> kappa3', L + 'smc.py',
     's_j = e_dot[j] + psi3 * e[j]', 's_j = e_dot[j] + kappa3 * e[j]'),
    ('NFTSMC: coefficient inverted', L + 'nftsmc.py',
     '/ (psi4 * r)', '* (psi4 * r)'),
    ('NFTSMC: exponent 2-q/p -> q/p-1', L + 'nftsmc.py',
     'sig(e_dot[j], 2.0 - r)', 'sig(e_dot[j], r - 1.0)'),
    ('NFTSMC: kappa5 s dropped', L + 'nftsmc.py',
     '(kappa5 * s_j + kappa6', '(kappa6'),
    ('NFTSMC: surface exponent q/p -> p/q', L + 'nftsmc.py',
     'psi4 * sig(e_dot[j], r)', 'psi4 * sig(e_dot[j], 1.0 / r)'),
    ('CTC: kp sign', L + 'ctc.py',
     'kd * e_dot[j] - kp * e[j]', 'kd * e_dot[j] + kp * e[j]'),
    ('torque: observer term sign', L + 'torque.py',
     'c.tau_raw[j] += psi_hat[j]', 'c.tau_raw[j] -= psi_hat[j]'),
    ('torque: upper clip dropped', L + 'torque.py',
     'if x > m:\n            x = m', 'if x > m:\n            x = x'),
    ('torque: error sign', L + 'torque.py',
     'c.e[j] = q[j] - c.q_ref[j]', 'c.e[j] = c.q_ref[j] - q[j]'),
    ('observer: Psi1 exponent 3/2 -> 5/2', O,
     'gamma * sig(e, 1.5)', 'gamma * sig(e, 2.5)'),
    ('observer: Psi2 sign term sign', O,
     '0.5 * sign(e) + 2.0', '-0.5 * sign(e) + 2.0'),
    ('observer: Psi2 2 gamma -> gamma', O,
     '2.0 * gamma * e', 'gamma * e'),
    ('observer: 3/2 gamma^2 -> gamma^2', O,
     '1.5 * gamma * gamma', 'gamma * gamma'),
    ('observer: dynamics at sample k', O,
     'forward_dynamics(dyn, ob.q, ob.qd, tau, ob.acc)',
     'forward_dynamics(dyn, q, qd, tau, ob.acc)'),
    ('observer: y3_hat dropped from y2_hat', O,
     '(ob.acc[j] + y3 + ob.xi1', '(ob.acc[j] + ob.xi1'),
    ('observer: xi1 -> xi2', O,
     'ob.xi1 * psi1(e, ob.gamma)', 'ob.xi2 * psi1(e, ob.gamma)'),
    ('observer: printed minus sign', O,
     'k2 = h * ob.sign * ob.xi2', 'k2 = -h * ob.sign * ob.xi2'),
    ('observer: psi_hat sign', O,
     'ob.psi_hat[i] = -acc', 'ob.psi_hat[i] = acc'),
    ('plant: viscous friction sign', P,
     'sign(qd[j]) + pl.viscous[j]', 'sign(qd[j]) - pl.viscous[j]'),
    ('plant: Coulomb friction dropped', P,
     'return pl.coulomb[j] * sign(qd[j]) + ', 'return '),
    ('plant: disturbance sin -> cos', P,
     'pl.amplitude[j] * sin(pl.omega * t)', 'pl.amplitude[j] * cos(pl.omega * t)'),
    ('plant: RK4 stage weight 2 -> 3', P,
     'h6 * (u[j] + 2.0 *', 'h6 * (u[j] + 3.0 *'),
    ('plant: RK4 second stage half step -> full', P,
     'pl.v2[j] = u[j] + hh * pl.a1[j]', 'pl.v2[j] = u[j] + h * pl.a1[j]'),
    ('plant: lumped truth sign', P,
     'out[j] = pl.applied[j] - out[j]', 'out[j] = pl.applied[j] + out[j]'),
    ('plant: encoder rounds down', P,
     'np.rint(x / pl.quantum)', 'np.floor(x / pl.quantum)'),
    ('dynamics: gravity sign', D,
     'al = (-g * d.gravity[0], -g * d.gravity[1], -g * d.gravity[2])',
     'al = (g * d.gravity[0], g * d.gravity[1], g * d.gravity[2])'),
    ('dynamics: parallel-axis shift dropped', D,
     'd.ci[par, r, k] += rir + shift', 'd.ci[par, r, k] += rir'),
    ('dynamics: Coriolis v x* h dropped', D,
     'd.frc[i, k] = fl[k] + e1[k]', 'd.frc[i, k] = fl[k]'),
    ('reference: velocity sign', R,
     'qd[j] = -a * w * sin(wt)', 'qd[j] = a * w * sin(wt)'),
    ('reference: acceleration w^2 -> w', R,
     'qdd[j] = -a * w * w * c', 'qdd[j] = -a * w * c'),
]
TESTS = ['test/controller/test_law_terms.py', 'test/controller/test_laws.py',
         'test/observer/test_usosmdo_terms.py', 'test/observer/test_usosmdo.py',
         'test/sim/test_plant_step.py', 'test/sim/test_plant.py', 'test/sim/test_model.py',
         'test/common/test_dynamics.py']


def main() -> int:
    """Apply every mutation in turn; returns 1 if any survived or could not be applied."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--only', default='', help='run the mutations whose name has this text')
    args = parser.parse_args()
    bad = 0
    with tempfile.TemporaryDirectory(prefix='fara-mutants-') as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for name, f, old, new in MUTATIONS:
            if args.only not in name:
                continue
            p = ROOT / f
            src = p.read_text()
            if src.count(old) != 1:
                print(f'{name:48s} NOT APPLICABLE ({src.count(old)} matches)', flush=True)
                bad += 1
                continue
            p.write_text(src.replace(old, new))
            try:
                r = subprocess.run(['scripts/test', '-q', '-x', '-p', 'no:cacheprovider',
                                    *TESTS], cwd=ROOT, capture_output=True, text=True, env=env)
                last = (r.stdout.strip().splitlines()[-1] if r.stdout.strip()
                        else r.stderr[-200:])
                bad += r.returncode == 0
                print(f'{name:48s} {"KILLED" if r.returncode else "SURVIVED"}  {last}',
                      flush=True)
            finally:
                p.write_text(src)
    return 1 if bad else 0


if __name__ == '__main__':
    raise SystemExit(main())
