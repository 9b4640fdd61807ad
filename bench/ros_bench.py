"""Benchmark of the ROS 2 suite (not a test): lockstep speed and realtime pacing.

Measured in one run, on this machine:

1. lockstep ``fara run`` in one process (plant, observer, controller on one executor) with the
   recorder in a process of its own (``--recorder-process``), and with the recorder on the same
   executor too (the default): real-time factor (simulated s per wall s);
2. lockstep, the four executables as separate processes, and with the observer and controller
   composed (``--processes --composed``: three processes): real-time factor and CPU per node;
   with ``--compare S``: the wall time of ``fara compare --duration S`` (a subprocess, from
   this warm venv); with ``--recorder-realtime S``: the share of states commanded in a realtime
   run of S s in one process, recorder as a process and on the executor;
3. realtime, the executables as separate processes (``--shapes separate,composed``: four, or
   three with ``fara_control``), one run per law (``--laws``) and shape, each
   beside the machine's floor measured in the same run (bench/floor.c, compiled with gcc now)
   and an outside subscriber: the figures of bench/realtime_bench.py as ratios to the floor;
4. with ``--soak S``: one realtime run of S s (600 for the 10-minute soak) reporting each
   node's resident memory at start and end, anything non-finite and any crash.

Goals: in-process lockstep with recording >= 3x real time, --processes >= 1.5x,
``fara compare --duration 30`` under 60 s; realtime: see realtime_bench.py. Every run takes a
ROS domain of its own (fara_bringup.domains).

    .venv/bin/python bench/ros_bench.py [--lockstep 10] [--compare 30] [--realtime 20] \
        [--laws ...] [--shapes separate,composed] [--soak 600]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

from fara_bringup.bringup import RunRequest, run
from fara_bringup.domains import lease_domain
import floor
import realtime_bench


def realtime(args: argparse.Namespace, tmp: Path) -> None:
    """Parts 3 and 4 (bench/realtime_bench.py)."""
    priorities = [None if p == 'config' else int(p) for p in args.plant_priority.split(',')]
    if args.realtime > 0:
        exe = floor.build(tmp)
        names = [s for s in args.shapes.split(',') if s]
        bad = sorted(set(names) - {'separate', 'composed'})
        if bad:
            raise SystemExit(f'ros_bench.py: unknown --shapes {", ".join(bad)} '
                             '(separate, composed)')
        shapes = [s == 'composed' for s in names]
        results = [realtime_bench.measure(law, args.realtime, tmp, exe, prio, args.node_priority,
                                          composed)
                   for prio in priorities for law in args.laws.split(',') if law
                   for composed in shapes]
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
    parser.add_argument('--shapes', default='separate',
                        help='comma-separated process shapes of the realtime runs, alternated '
                             'per law: separate (4 processes), composed (observer and '
                             'controller in one, fara_control)')
    parser.add_argument('--soak', type=float, default=0.0,
                        help='wall s of the realtime soak (600 = 10 min; 0: none)')
    parser.add_argument('--controller', default='proposed')
    parser.add_argument('--recorder-realtime', type=float, default=0.0,
                        help='also: realtime runs of S s in one process with the recorder as a '
                        'process and on the executor, states commanded (0: not)')
    parser.add_argument('--compare', type=float, default=0.0,
                        help='also time fara compare --duration S (0: not)')
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix='fara-ros-bench-'))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

    print(f'lockstep, {args.lockstep:g} s simulated, {args.controller}:')
    kinds = [('one process + recorder process', False, True, False, '(goal >= 3)'),
             ('one process, recorder included', False, False, False, '(goal >= 3)'),
             ('4 processes', True, False, False, '(goal >= 1.5)'),
             ('3 processes (composed)', True, False, True, '(goal >= 1.5)')]
    for label, processes, recorder_process, composed, goal in (kinds if args.lockstep > 0
                                                               else ()):
        with lease_domain() as lease:
            out = run(RunRequest(args.controller, 'lockstep', args.lockstep,
                                 tmp / f'lockstep_{processes}_{recorder_process}_{composed}',
                                 domain_id=lease.domain_id, recorder_process=recorder_process,
                                 composed=composed),
                      processes=processes)
        print(f'  {label:<32} {out.wall_time_s:7.2f} s wall   real-time factor '
              f'{out.real_time_factor:5.2f}   {goal}')
        if out.cpu_s:
            print('                 CPU: ' + ', '.join(
                f'{k} {100 * v / out.wall_time_s:.0f} %' for k, v in out.cpu_s.items()))
    for recorder_process in (True, False) if args.recorder_realtime > 0 else ():
        from fara_analysis import report
        from fara_analysis.bag import read_bag

        bag = tmp / f'realtime_recorder_{recorder_process}'
        with lease_domain() as lease:
            run(RunRequest(args.controller, 'realtime', args.recorder_realtime, bag,
                           domain_id=lease.domain_id, recorder_process=recorder_process))
        loop = report.analyze_run(read_bag(bag))['loop']
        how = 'recorder process' if recorder_process else 'recorder on the executor'
        print(f'realtime {args.recorder_realtime:g} s in one process, {how}: states commanded '
              f'{100 * loop["acted_on_fraction"]:.1f} %')
    if args.compare > 0:
        fara = Path(sys.executable).with_name('fara')
        start = time.monotonic()
        proc = subprocess.run([str(fara), 'compare', '--duration', f'{args.compare:g}', '--out',
                               str(tmp / 'compare')], capture_output=True, text=True)
        wall = time.monotonic() - start
        print(f'fara compare --duration {args.compare:g}: {wall:.1f} s wall, exit '
              f'{proc.returncode} (goal: < 60 s for 30 s)')

    realtime(args, tmp)
    print(f'bags in {tmp}')


if __name__ == '__main__':
    main()
