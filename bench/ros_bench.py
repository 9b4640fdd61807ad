"""Benchmark of the ROS 2 suite (not a test): lockstep speed and realtime pacing.

Measured in one run, on this machine:

1. lockstep, all four nodes in one process: real-time factor (simulated s per wall s);
2. lockstep, the four executables as separate processes: real-time factor;
3. realtime, the four executables as separate processes, one run per law (``--laws``), each
   beside the machine's floor measured in the same run (bench/floor.c, compiled with gcc now)
   and an outside subscriber: the figures of bench/realtime_bench.py as ratios to the floor;
4. with ``--soak S``: one realtime run of S s (600 for the 10-minute soak) reporting each
   node's resident memory at start and end, anything non-finite and any crash.

Goals (issue 3, 7): in-process lockstep >= 3x real time; realtime: see realtime_bench.py.

    .venv/bin/python bench/ros_bench.py [--lockstep 10] [--realtime 20] [--laws ...] [--soak 600]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import tempfile

from fara_bringup.bringup import RunRequest, run
import floor
import realtime_bench


def realtime(args: argparse.Namespace, tmp: Path) -> None:
    """Parts 3 and 4 (bench/realtime_bench.py)."""
    priorities = [None if p == 'config' else int(p) for p in args.plant_priority.split(',')]
    if args.realtime > 0:
        exe = floor.build(tmp)
        results = [realtime_bench.measure(law, args.realtime, tmp, exe, prio, args.node_priority)
                   for prio in priorities for law in args.laws.split(',') if law]
        realtime_bench.report(results)
    if args.soak > 0:
        realtime_bench.report_soak(
            realtime_bench.soak(args.controller, args.soak, tmp, priorities[0]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--lockstep', type=float, default=10.0,
                        help='simulated s per lockstep run')
    parser.add_argument('--realtime', type=float, default=20.0,
                        help='wall s per realtime run (0: none)')
    parser.add_argument('--laws', default='smc,nftsmc,proposed',
                        help='comma-separated laws of the realtime runs')
    parser.add_argument('--plant-priority', default='config',
                        help='comma-separated realtime_priority values of the plant loop, one '
                             'set of realtime runs each (config: config/plant.yaml\'s)')
    parser.add_argument('--node-priority', type=int, default=0,
                        help='experiment: run the observer and controller processes in '
                             'SCHED_FIFO at this priority (0: the normal scheduler)')
    parser.add_argument('--soak', type=float, default=0.0,
                        help='wall s of the realtime soak (600 = 10 min; 0: none)')
    parser.add_argument('--controller', default='proposed')
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix='fara-ros-bench-'))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

    print(f'lockstep, {args.lockstep:g} s simulated, {args.controller}:')
    for processes in (False, True) if args.lockstep > 0 else ():
        out = run(RunRequest(args.controller, 'lockstep', args.lockstep,
                             tmp / f'lockstep_{processes}'), processes=processes)
        how = '4 processes' if processes else 'one process'
        print(f'  {how:<14} {out.wall_time_s:7.2f} s wall   real-time factor '
              f'{out.real_time_factor:5.2f}' + ('   (goal >= 3)' if not processes else ''))
        if out.cpu_s:
            print('                 CPU: ' + ', '.join(
                f'{k} {100 * v / out.wall_time_s:.0f} %' for k, v in out.cpu_s.items()))

    realtime(args, tmp)
    print(f'bags in {tmp}')


if __name__ == '__main__':
    main()
