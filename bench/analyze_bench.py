"""Benchmark of ``fara analyze`` (not a test): seconds per bag and per simulated second.

Writes synthetic bags of 10 s, 30 s and 60 s with every topic of docs/interfaces.md at 1 kHz
(/clock, /joint_states, /disturbance_truth, /disturbance_estimate, /effort_controller/commands,
/reference; /diagnostics at 10 Hz; /robot_description once) into a temporary directory, then
times, best of ``--repeat``:

* read: :func:`fara_analysis.bag.read_bag` (rosbags + vectorised decoding);
* metrics: :func:`fara_analysis.report.analyze_run`;

and, once per bag, the figures (:func:`fara_analysis.figures.make_figures`, Figs 4-10).
Goal: reading + metrics of one 30 s bag in under 3 s.

    .venv/bin/python bench/analyze_bench.py [--durations 10,30,60] [--repeat 3] [--no-figures]

``--against DIR`` also times the ``read_bag`` of another version of the package (DIR: the
``src/fara_bringup`` of a checkout, e.g. ``git worktree add /tmp/old <commit>``), interleaved
with this one on the same bag in the same process (CPU time, best of 2 x ``--repeat``), and
prints the ratio (a before/after on a shared machine).
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import tempfile
import time

import numpy as np

from fara_analysis.bag import read_bag
from fara_analysis.report import analyze_run
from fara_common.model.robot import urdf_text

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from bag_writer import write_run_bag  # noqa: E402 - the tests' bag writer


def write_bag(path: Path, duration_s: float) -> Path:
    """A bag of ``duration_s`` at 1 kHz: eq 28 reference, a small tracking error, chattering
    torques, an observer estimate with a 50 Hz error."""
    t = np.arange(int(round(duration_s * 1000))) * 1e-3
    amp, w = np.array([0.5, 0.3, 0.2]), np.array([0.5, 1.0, 1.0])
    q_d = amp * (np.cos(np.outer(t, w)) - 1.0)
    qd_d = -amp * w * np.sin(np.outer(t, w))
    err = 0.1 * np.exp(-t / 0.1)[:, None] + 1e-6 * np.sin(2 * np.pi * 5 * t)[:, None]
    sign = np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)[:, None]
    tau = np.array([3.0, -20.0, 5.0]) + np.array([0.5, 1.0, 2.0]) * sign
    psi = np.array([4.0, 5.0, 6.0]) * np.sin(t)[:, None]
    psi_hat = psi + 0.01 * np.cos(2 * np.pi * 50 * t)[:, None]
    guard = np.zeros((t.size, 3), dtype=bool)
    return write_run_bag(path, t, q_d + err, qd_d, q_d=q_d, qd_d=qd_d, tau=tau,
                         psi_hat=psi_hat, psi=psi, controller='proposed', guard_active=guard,
                         saturated=guard, robot_description=urdf_text())


def other_read_bag(src: Path):  # noqa: ANN201
    """``read_bag`` of another checkout (``src``: its ``src/fara_bringup``): its
    ``fara_bringup`` and ``fara_common`` imported under their own names, this tree's put back in
    ``sys.modules`` afterwards (the function keeps the other tree's modules it was defined
    with, whatever the two trees' module layouts)."""
    import importlib

    roots = ('fara_bringup', 'fara_analysis', 'fara_common')
    mine = {k: sys.modules.pop(k) for k in list(sys.modules) if k.split('.')[0] in roots}
    sys.path[:0] = [str(src.parent / root) for root in roots]
    try:
        if (src.parent / 'fara_analysis').is_dir():
            return importlib.import_module('fara_analysis.bag').read_bag
        return importlib.import_module('fara_bringup.analysis.bag').read_bag  # before the split
    finally:
        del sys.path[:len(roots)]
        for k in [k for k in sys.modules if k.split('.')[0] in roots]:
            del sys.modules[k]
        sys.modules.update(mine)


def against(src: Path, durations: list[float], repeat: int) -> None:
    """Best read_bag time of the version in ``src`` and of this one, interleaved."""
    other_read = other_read_bag(src)
    with tempfile.TemporaryDirectory(prefix='fara-analyze-ab-') as tmp:
        for d in durations:
            bag = write_bag(Path(tmp) / f'ab_{d:g}s', d)
            best = {'this': float('inf'), 'other': float('inf')}
            for i in range(repeat):
                pair = [('this', read_bag), ('other', other_read)]
                for key, fn in pair if i % 2 else pair[::-1]:
                    start = time.process_time()  # CPU time: less sensitive to a loaded machine
                    fn(bag)
                    best[key] = min(best[key], time.process_time() - start)
            print(f'read_bag {d:g} s bag, CPU s: this {best["this"]:.3f}, {src} '
                  f'{best["other"]:.3f}, this / other = {best["this"] / best["other"]:.3f}')


def best_of(repeat: int, fn):  # noqa: ANN001, ANN201
    """(best wall time in s, last result) of ``repeat`` calls."""
    best, result = float('inf'), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--durations', default='10,30,60', help='bag lengths in s (default 10,30,60)')
    p.add_argument('--repeat', type=int, default=3, help='best of N for read and metrics')
    p.add_argument('--no-figures', action='store_true', help='skip timing the figures')
    p.add_argument('--against', metavar='DIR', help="another version's src/fara_bringup: time "
                   'its read_bag against this one (interleaved, best of --repeat x 2)')
    args = p.parse_args()
    durations = [float(d) for d in args.durations.split(',')]
    from matplotlib.figure import Figure

    from fara_analysis.figures import make_figures

    Figure().savefig(__import__('io').BytesIO(), format='png')  # warm-up: imports, font cache
    rows = []
    with tempfile.TemporaryDirectory(prefix='fara-analyze-bench-') as tmp:
        for d in durations:
            start = time.perf_counter()
            bag = write_bag(Path(tmp) / f'bag_{d:g}s', d)
            t_write = time.perf_counter() - start
            size_mb = sum(f.stat().st_size for f in bag.iterdir()) / 2**20
            t_read, run = best_of(args.repeat, lambda b=bag: read_bag(b))
            t_metrics, _ = best_of(args.repeat, lambda r=run: analyze_run(r))
            n_msgs = sum(run.message_counts.values())
            t_fig = float('nan')
            if not args.no_figures:
                start = time.perf_counter()
                make_figures([run], Path(tmp) / f'figs_{d:g}s')
                t_fig = time.perf_counter() - start
            rows.append((d, n_msgs, size_mb, t_write, t_read, t_metrics, t_fig))
            del run

    print(f'analyze benchmark: synthetic bags, every suite topic at 1 kHz, best of {args.repeat}')
    head = (f'{"sim s":>6} {"messages":>9} {"MB":>6} {"write s":>8} {"read s":>7} '
            f'{"metrics s":>9} {"read+met s":>10} {"per sim s":>9} {"figures s":>9}')
    print(head)
    for d, n, mb, tw, tr, tm, tf in rows:
        print(f'{d:>6g} {n:>9d} {mb:>6.1f} {tw:>8.2f} {tr:>7.3f} {tm:>9.3f} {tr + tm:>10.3f} '
              f'{(tr + tm) / d:>9.4f} {tf:>9.2f}')
    if args.against:
        against(Path(args.against), durations, 2 * args.repeat)
    by_d = {r[0]: r[4] + r[5] for r in rows}
    if 30.0 in by_d:
        verdict = 'met' if by_d[30.0] < 3.0 else 'NOT met'
        print(f'goal (30 s bag, read + metrics < 3 s): {verdict} ({by_d[30.0]:.2f} s)')


if __name__ == '__main__':
    main()
