"""Floor of ``fara study tuning``: the wall time of one closed-loop run, measured now.

Runs one evaluation of every law variant in each condition (the configured gains, the
condition's nominal sample, the study's default 10 s), ``--repeat`` times in this process, and
prints the median wall time per run and the implied lower bound for a study of ``--runs`` runs
on ``--jobs`` processes (``runs x median / jobs``: no optimiser, no process start, no report).
Compare a study's measured wall time with this floor taken in the same session: the machine's
speed varies between sessions.

    .venv/bin/python bench/tuning_floor.py [--duration 10] [--repeat 3] [--runs 4096] [--jobs 2]
"""

from __future__ import annotations

import argparse
from datetime import UTC, datetime
import statistics
import time

from fara_studies.common import ALL_LAWS
from fara_studies.run import RunSpec, execute
from fara_studies.tuning import conditions as cond
from fara_studies.tuning.search import variants


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--duration', type=float, default=10.0)
    p.add_argument('--repeat', type=int, default=3)
    p.add_argument('--runs', type=int, default=None,
                   help='runs of the study to bound (default: none)')
    p.add_argument('--jobs', type=int, default=2)
    args = p.parse_args()
    print(f'tuning floor, {datetime.now(UTC):%Y-%m-%d %H:%M UTC}, {args.duration:g} s runs')
    walls: list[float] = []
    for c in cond.CONDITIONS:
        s = cond.nominal(c)
        for v in variants(ALL_LAWS):
            spec = RunSpec('floor', 0, v.law, args.duration, plant=dict(s.plant),
                           control=v.control, observer_term=v.observer_term,
                           command_delay_steps=s.command_delay_steps)
            mine = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                execute(spec)
                mine.append(time.perf_counter() - t0)
            walls += mine
            print(f'  {c:9s} {v.label:20s} median {statistics.median(mine):.3f} s per run')
    med = statistics.median(walls)
    print(f'median over all: {med:.3f} s per run (min {min(walls):.3f}, max {max(walls):.3f})')
    if args.runs:
        print(f'floor for {args.runs} runs on {args.jobs} processes: '
              f'{args.runs * med / args.jobs:.0f} s')


if __name__ == '__main__':
    main()
