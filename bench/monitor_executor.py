"""What the monitor of ``fara run --processes`` costs on each executor (not a test).

The monitor (``fara run`` itself, or ``fara_run_watch`` under the launch file) takes every
``/joint_states`` through the gate subscription. This runs lockstep ``fara run --processes``
(proposed law, recorded) with the monitor on rclpy's EventsExecutor (what it uses) and on the
``SingleThreadedExecutor`` (what it used before), alternating, ``--rounds`` times; per round,
``--short`` and ``--long`` steps, and the figures are the differences (start-up cancels): the
monitor's CPU per step (this process), each node's, and the wall time per step.

    .venv/bin/python bench/monitor_executor.py [--rounds 2] [--short 2000] [--long 7000]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import resource
import tempfile
from typing import Any

from fara_bringup.bringup import RunRequest, run
from fara_bringup.domains import lease_domain
import fara_common.ros.executor as executor_mod


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def one_run(steps: int, tmp: Path) -> tuple[float, dict[str, float], float]:
    """(monitor CPU s, CPU s per node, wall s) of a lockstep run of ``steps`` steps."""
    bag = Path(tempfile.mkdtemp(dir=tmp)) / 'bag'
    with lease_domain() as lease:
        c0 = _cpu()
        out = run(RunRequest('proposed', 'lockstep', steps / 1000.0, bag,
                             domain_id=lease.domain_id), processes=True)
        return _cpu() - c0, dict(out.cpu_s), out.wall_time_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=2)
    parser.add_argument('--short', type=int, default=2000)
    parser.add_argument('--long', type=int, default=7000)
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    tmp = Path(tempfile.mkdtemp(prefix='fara-monitor-'))
    n = args.long - args.short
    events = executor_mod.make_executor

    def single(context: Any = None) -> Any:
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)

    for r in range(args.rounds):
        for name, make in (('EventsExecutor', events), ('SingleThreadedExecutor', single)):
            executor_mod.make_executor = make
            try:
                m_long, n_long, w_long = one_run(args.long, tmp)
                m_short, n_short, w_short = one_run(args.short, tmp)
            finally:
                executor_mod.make_executor = events
            nodes = ', '.join(f'{k} {(n_long[k] - n_short[k]) / n * 1e6:.0f}' for k in n_long)
            print(f'round {r + 1}, monitor on the {name:<22}: monitor '
                  f'{(m_long - m_short) / n * 1e6:6.0f} us CPU per step; nodes (us CPU per '
                  f'step) {nodes}; wall {(w_long - w_short) / n * 1e6:6.0f} us per step',
                  flush=True)
    print(f'load average at the end: {os.getloadavg()[0]:.1f}')


if __name__ == '__main__':
    main()
