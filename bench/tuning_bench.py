"""``fara study tuning`` timed beside a bare Pinocchio ABA call measured in the same run (not a
test).

Runs the study (by default at the sizes of its 2026-12-21 default: one seed, 5 held-out
samples; ``--args`` to change them) into a new temporary directory, then prints its wall time,
its runs and simulated steps, the wall time per simulated step of all runs (the study's
``cost.runs_s`` over its steps), that figure in bare ABA calls (``pinocchio.aba`` from Python,
best of 5 before and after the study), and the optimiser's share (``cost.optimiser_s``).
Goals: the study <= 6 min wall; <= 3 ABA calls per simulated step on two workers.

    .venv/bin/python bench/tuning_bench.py [--jobs 2] [--args "--seeds 1 --holdout 5"]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import shlex
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np
import pinocchio as pin

from fara_common.model import RobotModel

ROOT = Path(__file__).resolve().parents[1]


def aba_us() -> float:
    """Best of 5 x 20000 ``pinocchio.aba`` calls from Python (us, CPU of this process)."""
    model = RobotModel()
    q, qd, tau = np.array([0.1, -0.2, 0.3]), np.array([0.1, 0.2, -0.1]), np.array([1.0, 20.0, 5.0])
    pm, pd = model.model, model.data
    n = 20000
    return min(timeit.repeat(lambda: pin.aba(pm, pd, q, qd, tau), number=n, repeat=5,
                             timer=time.process_time)) / n * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--jobs', type=int, default=2, help='worker processes (default 2)')
    parser.add_argument('--args', default='--seeds 1 --holdout 5',
                        help='more options of fara study tuning (default: the sizes of its '
                        'earlier default, "--seeds 1 --holdout 5")')
    args = parser.parse_args()
    before = aba_us()
    with tempfile.TemporaryDirectory(prefix='fara-tuning-bench-') as tmp:
        out = Path(tmp) / 'study'
        cmd = [str(ROOT / '.venv' / 'bin' / 'fara'), 'study', 'tuning', '--jobs',
               str(args.jobs), '--out', str(out), *shlex.split(args.args)]
        start = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        cost = json.loads((out / 'results.json').read_text())['cost']
    after = aba_us()
    aba = min(before, after)
    per_step_us = cost['runs_s'] / cost['simulated_steps'] * 1e6
    print(f'fara study tuning {args.args} --jobs {args.jobs}: {wall:.1f} s wall '
          f'(goal <= 360 s: {"ok" if wall <= 360 else "miss"}), {cost["runs"]} runs, '
          f'{cost["simulated_steps"]} simulated steps')
    print(f'  runs: {cost["runs_s"]:.1f} s, {per_step_us:.2f} us wall per simulated step = '
          f'{per_step_us / aba:.2f} bare ABA calls (ABA {before:.2f} us before, {after:.2f} us '
          f'after; goal <= 3: {"ok" if per_step_us <= 3 * aba else "miss"})')
    print(f'  optimiser (Optuna: samplers, asks, tells): {cost["optimiser_s"]:.1f} s = '
          f'{cost["optimiser_s"] / wall:.1%} of the wall time')
    return 0


if __name__ == '__main__':
    sys.exit(main())
