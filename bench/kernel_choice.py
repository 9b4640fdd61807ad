"""The kernel choice in numbers (not a test): the suite's compiled forward dynamics of the arm
(numba, built from the ``pinocchio.Model``) inside a compiled loop, beside ``pinocchio.aba``
called from Python and, if it was built (see bench/pinocchio_aba.cpp), Pinocchio's own ABA in a
C++ loop, all in one run.

    .venv/bin/python bench/kernel_choice.py [--cxx /tmp/pinocchio_aba]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import subprocess
import time
import timeit

from numba import njit
import numpy as np
import pinocchio as pin

from fara_common.model.dynamics import forward_dynamics, from_pinocchio
from fara_common.model.robot import RobotModel

CALLS = 1_000_000


@njit
def _loop(dyn, n, out):  # noqa: ANN001, ANN202 - numba
    q = np.full(3, 0.1)
    v = np.full(3, 0.1)
    tau = np.full(3, 0.1)
    acc = 0.0
    for i in range(n):
        q[0] = 1e-7 * i  # as the C++ loop does
        forward_dynamics(dyn, q, v, tau, out)
        acc += out[0]
    return acc


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--cxx', type=Path, help='the built bench/pinocchio_aba.cpp')
    args = parser.parse_args()
    robot = RobotModel()
    dyn = from_pinocchio(robot.model)
    out = np.zeros(3)
    _loop(dyn, 10, out)  # compile
    best = min(_timed(lambda: _loop(dyn, CALLS, out)) for _ in range(3))
    print(f'numba forward dynamics, compiled loop: {best / CALLS * 1e9:7.1f} ns a call')
    q = np.full(3, 0.1)
    n = 100_000
    aba = min(timeit.repeat(lambda: pin.aba(robot.model, robot.data, q, q, q), number=n,
                            repeat=3)) / n
    print(f'pinocchio.aba from Python:             {aba * 1e9:7.1f} ns a call')
    if args.cxx is not None:
        for _ in range(2):
            line = subprocess.run([str(args.cxx)], capture_output=True, text=True,
                                  check=True).stdout.split()
            print(f'pinocchio::aba, C++ loop:              {float(line[2]):7.1f} ns a call')


def _timed(run) -> float:  # noqa: ANN001
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


if __name__ == '__main__':
    main()
