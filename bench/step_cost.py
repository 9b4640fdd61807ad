"""What a lockstep step of the suite costs beside the bare rclpy topology (not a test).

Measured in one run, alternating, ``--rounds`` times:

* **the floor**: ``bench/lockstep_floor.py``'s topology (the suite's nodes, topics, QoS and
  message sizes in one process on the EventsExecutor, raw, callbacks that only pass the step
  on), with the recorder's subscriptions;
* **the suite**: ``fara run`` in one process, lockstep, recording (``fara_bringup.bringup.run``
  in this process), the proposed law;
* **the algorithms**: the offline closed loop (``fara_studies.closed_loop.ClosedLoop``: the
  same plant, observer and law, the nodes' step order, truth computed as the plant node does),
  the part of a step no ROS layer can remove.

The floor spins as the suite does (``SlicedSpin``, ``bench/lockstep_floor.py --spin sliced``).
``layer = suite - floor - algorithms`` is what the suite's nodes add to rclpy and the maths:
decoding, validation, bookkeeping, diagnostics, timers, the recorder's queue and writer thread.

Each is run twice, ``--short`` and ``--long`` steps (simulated ms), and the figures are the
difference of the two (per step of the steady state: start-up, discovery and the bag's summary
cancel). Wall time per step comes from the run's own clock, CPU time from this process's
``time.process_time`` (every thread: the recorder's writer thread is part of the suite's step).
The ratio suite / floor is the goal's figure (<= 2 in one run); the best and median over the
rounds are printed, as the machine's speed moves between runs.

    .venv/bin/python bench/step_cost.py [--rounds 3] [--short 2000] [--long 7000]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import statistics
import tempfile
import time

from fara_bringup.domains import lease_domain
import lockstep_floor


def floor_step(steps: int) -> tuple[float, float]:
    """(wall s, CPU s) of ``steps`` steps of the floor."""
    with lease_domain() as lease:
        wall_us, cpu_us = lockstep_floor.measure(steps, 10, True, lease.domain_id)
    return wall_us * steps / 1e6, cpu_us * steps / 1e6


def algorithms_step(steps: int, law: str) -> tuple[float, float]:
    """(wall s, CPU s) of ``steps`` steps of the offline loop."""
    from fara_studies.closed_loop import ClosedLoop
    from fara_studies.run_config import load_run_config, with_controller

    cfg = with_controller(load_run_config(), law)
    loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
    t0, c0 = time.perf_counter(), time.process_time()
    loop.run(steps / 1000.0, truth=True)
    return time.perf_counter() - t0, time.process_time() - c0


def suite_step(steps: int, tmp: Path, law: str) -> tuple[float, float]:
    """(wall s, CPU s) of a lockstep in-process run of ``steps`` steps: wall from its first
    step, CPU of the whole call (the fixed costs cancel in the difference)."""
    from fara_bringup.bringup import RunRequest, run

    bag = Path(tempfile.mkdtemp(dir=tmp)) / 'bag'
    with lease_domain() as lease:
        cpu0 = time.process_time()
        out = run(RunRequest(law, 'lockstep', steps / 1000.0, bag, domain_id=lease.domain_id))
        cpu = time.process_time() - cpu0
    return out.wall_time_s, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--short', type=int, default=2000, help='steps of the short runs')
    parser.add_argument('--long', type=int, default=7000, help='steps of the long runs')
    parser.add_argument('--law', default='proposed')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    tmp = Path(tempfile.mkdtemp(prefix='fara-step-cost-'))
    n = args.long - args.short
    rows = []
    for r in range(args.rounds):
        f_long, f_short = floor_step(args.long), floor_step(args.short)
        s_long, s_short = suite_step(args.long, tmp, args.law), suite_step(args.short, tmp,
                                                                           args.law)
        a_long, a_short = algorithms_step(args.long, args.law), algorithms_step(args.short,
                                                                                args.law)
        floor_wall, floor_cpu = ((a - b) / n * 1e6 for a, b in zip(f_long, f_short))
        suite_wall, suite_cpu = ((a - b) / n * 1e6 for a, b in zip(s_long, s_short))
        alg_wall, alg_cpu = ((a - b) / n * 1e6 for a, b in zip(a_long, a_short))
        rows.append((floor_wall, floor_cpu, suite_wall, suite_cpu))
        print(f'round {r + 1}: floor {floor_wall:6.1f} us wall {floor_cpu:6.1f} us CPU per '
              f'step; suite {suite_wall:6.1f} us wall {suite_cpu:6.1f} us CPU; algorithms '
              f'{alg_wall:5.1f} us wall; suite / floor {suite_wall / floor_wall:4.2f} wall, '
              f'{suite_cpu / floor_cpu:4.2f} CPU; (floor + algorithms) / floor '
              f'{(floor_wall + alg_wall) / floor_wall:4.2f}; layer '
              f'{suite_wall - floor_wall - alg_wall:6.1f} us wall', flush=True)
    walls = [s / f for f, _, s, _ in rows]
    cpus = [s / f for _, f, _, s in rows]
    print(f'suite / floor over {args.rounds} rounds: wall best {min(walls):.2f} median '
          f'{statistics.median(walls):.2f}; CPU best {min(cpus):.2f} median '
          f'{statistics.median(cpus):.2f} (goal <= 2)')
    print(f'load average at the end: {os.getloadavg()[0]:.1f}')


if __name__ == '__main__':
    main()
