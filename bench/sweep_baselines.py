"""Sensitivity of the baselines (SMC, NFTSMC) to their gains, offline (not a test); and of
the proposed law to its singularity guard and to the observer term.

The paper gives no gains for SMC and NFTSMC, only that both use the same switching gain. This
sweep shows how their RMSE (eq 31 over [2 s, end]) and chattering (mean |dtau|) move with the
gains around the defaults of config/controller.yaml, so a reader can judge that the defaults
are not chosen to lose. It also prints the bound the switching gain has to dominate:
max |y3| = max |M_c^-1 psi| (rad/s^2) along a run.

    .venv/bin/python bench/sweep_baselines.py [--duration 10]
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from fara_analysis import metrics
from fara_common.model import RobotModel
from fara_controller.config import controller_setup
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config


def run(raw: dict, duration: float, cfg) -> tuple[np.ndarray, np.ndarray, float]:
    setup = controller_setup(raw)
    loop = ClosedLoop(cfg.plant, cfg.observer, setup)
    rec = loop.run(duration)
    err = rec.q_rad - rec.q_ref_rad
    return (metrics.rmse(rec.t_s, err, 2.0), metrics.mean_abs_dtau(rec.tau_nm),
            float(np.abs(rec.tau_nm).max()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=10.0, help='simulated s per run')
    args = parser.parse_args()
    cfg = load_run_config()
    base = dict(cfg.raw['controller'])

    loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
    rec = loop.run(args.duration, truth=True)
    psi = rec.psi_nm
    model = RobotModel()
    y3 = np.array([np.linalg.solve(model.mass_matrix(q), -p) for q, p in zip(rec.q_rad, psi)])
    print(f'max |y3| = max |M_c^-1 psi| per joint along a proposed-law run: '
          f'{np.abs(y3).max(axis=0).round(2).tolist()} rad/s^2')

    def fmt(v: np.ndarray) -> str:
        return ' '.join(f'{x:9.2e}' for x in v)

    print('\nSMC (eq 29): kappa3 = 10 1/s; defaults psi3 = 10 1/s, kappa4 = 10 rad/s^2')
    print(f"{'psi3':>6}{'kappa4':>8}  {'RMSE j1..j3 (rad)':<30}{'mean|dtau| j1..j3 (N m)':<30}")
    for psi3, k4 in itertools.product((5.0, 10.0, 20.0, 40.0), (5.0, 10.0, 20.0)):
        raw = dict(base, controller='smc', **{'smc.psi3': psi3, 'smc.kappa4': k4})
        r, d, _ = run(raw, args.duration, cfg)
        print(f'{psi3:>6g}{k4:>8g}  {fmt(r):<30}{fmt(d):<30}')

    print('\nNFTSMC: q/p = 5/3, kappa5 = 10; defaults psi4 = 0.1, kappa6 = 10 rad/s^2')
    print(f"{'psi4':>6}{'kappa6':>8}  {'RMSE j1..j3 (rad)':<30}{'mean|dtau| j1..j3 (N m)':<30}")
    for psi4, k6 in itertools.product((0.02, 0.05, 0.1, 0.2, 0.5), (5.0, 10.0, 20.0)):
        raw = dict(base, controller='nftsmc', **{'nftsmc.psi4': psi4, 'nftsmc.kappa6': k6})
        r, d, _ = run(raw, args.duration, cfg)
        print(f'{psi4:>6g}{k6:>8g}  {fmt(r):<30}{fmt(d):<30}')

    print('\nProposed law: singularity guard epsilon (rad/s) and the observer term (ablation)')
    print(f"{'epsilon':>8}{'observer':>9}  {'RMSE j1..j3 (rad)':<30}"
          f"{'mean|dtau| j1..j3 (N m)':<30}")
    for eps, obs in ((5e-5, True), (1e-4, True), (2e-4, True), (5e-4, True), (1e-3, True),
                     (2e-4, False)):
        raw = dict(base, controller='proposed', use_observer=obs, **{'proposed.epsilon': eps})
        r, d, _ = run(raw, args.duration, cfg)
        print(f'{eps:>8g}{"on" if obs else "off":>9}  {fmt(r):<30}{fmt(d):<30}')


if __name__ == '__main__':
    main()
