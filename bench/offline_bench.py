"""Benchmark of the offline closed loop (not a test): microseconds per control step per law.

Prints, measured in this one run, the cost of one control step of each law (plant RK4 +
observer + controller, every step in the compiled loop), the cost of one bare Pinocchio ABA
call from Python on the same model (``pinocchio.aba``: the floor), and their ratio. Goal: a
step (proposed, with observer) costs at most 5 ABA calls. Both wall time and this process's CPU
time are shown: on a shared machine the CPU time is the steadier figure (another process on the
same core inflates the wall time only).

    .venv/bin/python bench/offline_bench.py [--duration 30] [--repeat 3] [--breakdown]

``--breakdown`` also times each compiled part of one proposed-law step called alone from Python
as the nodes call it, and sums them per node (goal: each node's algorithm share per message
<= 10 us) (best of 5 x 5000 calls at a state from the middle of a run, in CPU time of
this process; each call includes the wrapper's Python that the compiled loop does not pay).
"""

from __future__ import annotations

import argparse
import time
import timeit

import numpy as np
import pinocchio as pin

from fara_common.model import RobotModel
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config, with_controller


def bare_aba_us(repeat: int) -> float:
    """Best-of-``repeat`` CPU cost of one ``pinocchio.aba`` call from Python (us) at a generic
    state."""
    model = RobotModel()
    q, qd, tau = np.array([0.1, -0.2, 0.3]), np.array([0.1, 0.2, -0.1]), np.array([1.0, 20.0, 5.0])
    pm, pd = model.model, model.data
    n = 20000
    best = min(timeit.repeat(lambda: pin.aba(pm, pd, q, qd, tau), number=n, repeat=repeat,
                             timer=time.process_time))
    return best / n * 1e6


def breakdown(base) -> None:
    """Best-of-5 cost (us) of each compiled part of one proposed-law step, called alone."""
    cfg = with_controller(base, 'proposed')
    loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
    loop.run(1.0)
    plant, usosmdo, ctl = loop.plant, loop.observer.observer, loop.controller
    q, qd, tau = plant.q, plant.qd, plant.applied_torque_nm
    psi = usosmdo.disturbance_torque_nm()
    core = loop.plant_core
    parts = {  # what each node calls per message: the compiled entry points, their wrappers
        'plant: step (RK4: 4 forward dynamics)': lambda: plant.step(tau),
        'plant: ground truth psi (1 forward dynamics)': core.truth_nm,
        'observer: sample (1 forward dynamics, CRBA)': lambda: usosmdo.take(1_000_000, q,
                                                                            qd, tau),
        'controller: step (reference, law, RNEA, clip)': lambda: ctl.step(q, qd, 1.0, psi),
    }
    n = 5000
    total = 0.0
    per_node: dict[str, float] = {}
    print('where the time goes (proposed law, each part called alone from Python; CPU us):')
    for name, f in parts.items():
        us = min(timeit.repeat(f, number=n, repeat=5, timer=time.process_time)) / n * 1e6
        total += us
        node = name.split(':')[0]
        per_node[node] = per_node.get(node, 0.0) + us
        print(f'  {name:<46}{us:>8.2f} us')
    for node, us in per_node.items():
        print(f'  {"algorithm share per message, " + node:<46}{us:>8.2f} us'
              f'  (goal <= 10 us: {"ok" if us <= 10 else "miss"})')
    loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
    c0 = time.process_time()
    rec = loop.run(3.0)
    step_us = (time.process_time() - c0) / rec.t_s.size * 1e6
    print(f'  {"sum of the parts":<46}{total:>8.2f} us')
    print(f'  {"whole loop step (3 s run, compiled loop)":<46}{step_us:>8.2f} us')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=30.0, help='simulated s per run')
    parser.add_argument('--repeat', type=int, default=3, help='runs per law (best is kept)')
    parser.add_argument('--breakdown', action='store_true', help='time each part of a step')
    args = parser.parse_args()
    base = load_run_config()
    if args.breakdown:
        breakdown(base)
    aba = bare_aba_us(args.repeat)
    print(f'bare pinocchio ABA call: {aba:.2f} us')
    print(f"{'law':<10}{'us/step':>10}{'cpu us':>10}{'cpu/ABA':>8}{'30 s run (s)':>14}"
          f"{'<= 5 ABA':>10}")
    for law in ('proposed', 'smc', 'nftsmc', 'ctc'):
        cfg = with_controller(base, law)
        best, best_cpu = np.inf, np.inf
        for _ in range(args.repeat):
            loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
            t0, c0 = time.perf_counter(), time.process_time()
            rec = loop.run(args.duration)
            best = min(best, (time.perf_counter() - t0) / rec.t_s.size)
            best_cpu = min(best_cpu, (time.process_time() - c0) / rec.t_s.size)
        us, cpu = best * 1e6, best_cpu * 1e6
        run30 = best * 30000
        goal = 'ok' if cpu <= 5 * aba else 'miss'
        print(f'{law:<10}{us:>10.2f}{cpu:>10.2f}{cpu / aba:>8.2f}{run30:>14.3f}{goal:>10}')


if __name__ == '__main__':
    main()
