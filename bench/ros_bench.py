"""Benchmark of the ROS 2 suite (not a test): lockstep speed and realtime pacing.

Measured in one run, on this machine:

1. lockstep, all four nodes in one process: real-time factor (simulated s per wall s);
2. lockstep, the four executables as separate processes: real-time factor;
3. realtime with all four nodes (separate processes, so CPU is per node), over at least 60 s:
   mean /joint_states rate and p50 / p99 / max inter-message period at the recorder (its
   receive times: what a subscriber sees), how often the plant fell behind its absolute
   deadlines by more than 0.1 s and skipped (gaps in the header stamps, which are the
   scheduled times), and CPU per node (user + system time / wall time);
4. the same realtime run in one process (rate and periods only).

Goals (issue 3): in-process lockstep >= 3x real time; realtime mean rate >= 999 Hz with a
p99 period <= 1.5 ms.

    .venv/bin/python bench/ros_bench.py [--lockstep 10] [--realtime 60]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import tempfile

import numpy as np

from fara_bringup.analysis.bag import read_bag
from fara_bringup.bringup import RunRequest, run


def periods_ms(ns: np.ndarray) -> np.ndarray:
    return np.diff(np.sort(ns.astype(np.int64))) / 1e6


def describe(label: str, ns: np.ndarray) -> str:
    p = periods_ms(ns)
    rate = (ns.size - 1) / ((ns.max() - ns.min()) / 1e9)
    return (f'  {label:<34} mean rate {rate:8.2f} Hz   period p50 {np.percentile(p, 50):.3f} '
            f'p99 {np.percentile(p, 99):.3f} max {p.max():.3f} ms')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--lockstep', type=float, default=10.0,
                        help='simulated s per lockstep run')
    parser.add_argument('--realtime', type=float, default=60.0, help='wall s per realtime run')
    parser.add_argument('--controller', default='proposed')
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix='fara-ros-bench-'))

    print(f'lockstep, {args.lockstep:g} s simulated, {args.controller}:')
    for processes in (False, True):
        out = run(RunRequest(args.controller, 'lockstep', args.lockstep,
                             tmp / f'lockstep_{processes}'), processes=processes)
        how = '4 processes' if processes else 'one process'
        print(f'  {how:<14} {out.wall_time_s:7.2f} s wall   real-time factor '
              f'{out.real_time_factor:5.2f}' + ('   (goal >= 3)' if not processes else ''))
        if out.cpu_s:
            print('                 CPU: ' + ', '.join(
                f'{k} {100 * v / out.wall_time_s:.0f} %' for k, v in out.cpu_s.items()))

    for processes in (True, False):
        how = '4 processes' if processes else 'one process'
        bag = tmp / f'realtime_{processes}'
        out = run(RunRequest(args.controller, 'realtime', args.realtime, bag), processes=processes)
        data = read_bag(bag)
        js = data.joint_states
        print(f'realtime, {how}, {out.wall_time_s:.1f} s wall, {len(js)} /joint_states recorded '
              f'(goal: mean >= 999 Hz, p99 <= 1.5 ms):')
        print(describe('received (recorder log times)', js.log_time_ns))
        stamps = np.sort(js.stamp_ns.astype(np.int64))
        skipped = np.diff(stamps) > 1.5e6
        print(f'  plant stamps: mean rate '
              f'{(stamps.size - 1) / ((stamps[-1] - stamps[0]) / 1e9):.2f}'
              f' Hz; {int(skipped.sum())} skips (the plant fell > 0.1 s behind its deadlines and '
              f'resynchronised), longest {np.diff(stamps).max() / 1e6:.0f} ms')
        if data.commands is not None:
            print(f'  commands received by the recorder: {len(data.commands)} '
                  f'({len(data.commands) / len(js):.3f} per state)')
        if out.cpu_s:
            print('  CPU per node (% of one core): ' + ', '.join(
                f'{k} {100 * v / out.wall_time_s:.0f}' for k, v in out.cpu_s.items()))
    print(f'bags in {tmp}')


if __name__ == '__main__':
    main()
