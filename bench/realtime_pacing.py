"""How to pace the realtime plant in one process (not a test): the variants side by side.

``fara run --mode realtime`` without ``--processes`` runs the plant, observer, controller and
recorder on one executor in this process; what paces the plant's steps is the plant's
``pacing`` (:mod:`fara_sim.pacing`; ``fara run`` sets ``executor`` here). Each variant
is a 20 s run of the proposed law (``--duration``), alternated ``--rounds`` times, with the
machine's floor beside it (bench/floor.c: a process that only sleeps to absolute 1 ms
deadlines, its period p99 over the same time):

* ``thread``: the plant's ``pacing: thread``, zero-order hold on the latest command (what the
  plant node does in a process of its own);
* ``thread+await``: the same, but each tick first waits up to 5 ms for a command that came
  after the last state went out (a patch made here: the answer to every state is applied);
* ``thread+await, 5 ms switch``: the same with CPython's default thread switch interval
  (5 ms) instead of the plant's 0.2 ms (:data:`fara_sim.pacing.SWITCH_INTERVAL_S`);
* ``executor``: ``pacing: executor``, a steady timer on the executor steps the plant every
  1 ms, so the chain and the step share one thread (what ``fara run`` sets in one process);
* ``executor, 5 ms switch``: the same with CPython's default switch interval.

Figures per run, from the bag (``fara analyze``'s own loop timing and metrics): states acted on
(%), states per wall second (states published over the run's wall time), the plant's stretches
and simulated time given up, state-to-command latency p99 (ms, recorder log times), RMSE of eq 31
per joint against Table 3, the observer's 10 ms-mean error (N m).

    .venv/bin/python bench/realtime_pacing.py [--rounds 2] [--duration 20] [--only NAME ...]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any

import numpy as np

from fara_analysis.bag import read_bag
from fara_analysis.loop_timing import loop_timing
from fara_analysis.metrics import PAPER_TABLE3_RMSE_RAD
from fara_analysis.report import analyze_run
from fara_bringup.bringup import RunRequest, run
from fara_bringup.domains import lease_domain
import floor as floor_mod

AWAIT_S = 0.005


@dataclass(frozen=True)
class Variant:
    name: str
    pacing: str
    switch_interval_s: float | None = None
    """Replaces the plant's switch interval (None: the plant's own)."""
    await_s: float = 0.0
    """Thread pacing: each tick waits this long at most for the answer to the last state."""


VARIANTS = [
    Variant('thread', 'thread'),
    Variant('thread+await', 'thread', await_s=AWAIT_S),
    Variant('thread+await, 5 ms switch', 'thread', switch_interval_s=5e-3, await_s=AWAIT_S),
    Variant('executor', 'executor'),
    Variant('executor, 5 ms switch', 'executor', switch_interval_s=5e-3),
]


def _patch(variant: Variant) -> list[tuple[Any, str, Any]]:
    """Monkeypatches for ``variant`` (undone by :func:`_unpatch`)."""
    import threading

    from fara_sim.nodes import plant_node

    saved = []
    if variant.switch_interval_s is not None:
        interval = variant.switch_interval_s

        def set_switch(_interval: float = interval) -> None:
            sys.setswitchinterval(interval)
        saved.append((plant_node, 'set_switch_interval', plant_node.set_switch_interval))
        plant_node.set_switch_interval = set_switch
    if variant.await_s > 0:
        cls, wait_s = plant_node.PlantNode, variant.await_s
        saved += [(cls, name, getattr(cls, name))
                  for name in ('_on_command', '_tick', '_publish_state')]
        on_command, tick, publish = cls._on_command, cls._tick, cls._publish_state

        def answered(self: Any) -> threading.Event:
            if not hasattr(self, '_answered'):
                self._answered = threading.Event()
            return self._answered

        def await_on_command(self: Any, raw: bytes) -> None:
            on_command(self, raw)
            answered(self).set()

        def await_tick(self: Any) -> None:
            answered(self).wait(wait_s)
            tick(self)

        def await_publish(self: Any) -> None:
            answered(self).clear()  # before the state goes out: its answer may come at once
            publish(self)
        cls._on_command, cls._tick, cls._publish_state = (await_on_command, await_tick,
                                                          await_publish)
    return saved


def _unpatch(saved: list[tuple[Any, str, Any]]) -> None:
    for owner, name, value in saved:
        setattr(owner, name, value)


def measure(variant: Variant, duration_s: float, tmp: Path, floor_exe: Path) -> dict[str, Any]:
    bag = Path(tempfile.mkdtemp(dir=tmp)) / 'bag'
    fl = floor_mod.Floor(floor_exe, tmp / f'floor_{time.monotonic_ns()}.bin')
    saved = _patch(variant)
    before = sys.getswitchinterval()
    try:
        with lease_domain() as lease:
            t0 = time.monotonic_ns()
            out = run(RunRequest('proposed', 'realtime', duration_s, bag,
                                 overrides={'plant': {'pacing': variant.pacing}},
                                 domain_id=lease.domain_id))
            t1 = time.monotonic_ns()
        wakes = fl.stop()
    finally:
        _unpatch(saved)
        sys.setswitchinterval(before)
        fl.kill()
    periods = floor_mod.periods_ms(wakes, t0, t1)
    data = read_bag(bag)
    timing = loop_timing(data)
    summary = analyze_run(data)
    smooth = summary.get('observer_rms_error_smoothed')
    return {
        'acted': timing['acted_on_fraction'], 'states': timing['states'],
        'per_s': timing['states'] / out.wall_time_s,
        'stretches': timing['plant_stretches'], 'given_s': timing['plant_stretched_s'],
        'lat_p99': timing['latency_ms_p99'], 'stall': timing['largest_stall_ms'],
        'rmse': list(summary['rmse_rad']),
        'obs': None if smooth is None else max(smooth),
        'floor_p99': float(np.percentile(periods, 99)) if periods.size else float('nan'),
    }


def line(name: str, r: dict[str, Any]) -> str:
    paper = PAPER_TABLE3_RMSE_RAD['proposed']
    ratio = '/'.join(f'{v / p:.2f}' for v, p in zip(r['rmse'], paper))
    given = '-' if r['given_s'] is None else f"{r['given_s']:.3f}"  # type: ignore[index]
    obs = '-' if r['obs'] is None else f"{r['obs']:.3f}"
    return (f"{name:<28} acted on {100 * r['acted']:6.2f} %  {r['per_s']:6.1f} states/s  "
            f"stretches {r['stretches']} ({given} s)  latency p99 {r['lat_p99']:.3f} ms  "
            f"stall {r['stall']:.1f} ms  RMSE/Table 3 {ratio}  observer {obs} N m  "
            f"floor p99 {r['floor_p99']:.3f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=2)
    parser.add_argument('--duration', type=float, default=20.0, help='wall s per run')
    parser.add_argument('--only', nargs='*', default=None, help='variant names to run')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    tmp = Path(tempfile.mkdtemp(prefix='fara-rt-pacing-'))
    floor_exe = floor_mod.build(tmp)
    chosen = [v for v in VARIANTS if args.only is None or v.name in args.only]
    for r in range(args.rounds):
        for variant in chosen:
            print(f'round {r + 1}: ' + line(variant.name, measure(variant, args.duration, tmp,
                                                                    floor_exe)), flush=True)


if __name__ == '__main__':
    main()
