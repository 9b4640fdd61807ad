"""Flame graphs of ``fara run``, one per mode, with py-spy (not a test; py-spy from PyPI).

For each mode it runs ``py-spy record`` on a run of the proposed law and writes, under
``--out`` (default ``bench/flame``):

* ``<mode>.svg``: the flame graph (open it in a browser; click to zoom);
* ``<mode>.txt``: where the loop's samples go: the share of the samples inside the run's
  spinning (``supervise``, or in ``processes`` each node's ``spin``) per node callback and per
  function (self), computed from py-spy's raw output.

Each mode is recorded twice, once per format (py-spy writes one per recording): the ``.svg``
and the ``.txt`` come from two runs of the same command.

Modes: ``lockstep`` (one process, 10 s simulated), ``realtime`` (one process, 10 s wall),
``processes`` (lockstep, four processes, ``--subprocesses``: one graph with every node's
process). Sampling at ``--rate`` Hz stops the process for each sample (py-spy's default,
blocking), so the run is slower than without py-spy and a realtime run falls behind more: the
graphs give shares, not times (bench/step_cost.py measures times). On this VM py-spy also
counts sleeping threads (the recorder's writer thread in ``time.sleep``, the executor waiting
in ``spin_until_future_complete``): the ``.txt`` names those idle frames and leaves them out
of the shares.

    .venv/bin/python bench/flame.py [--modes lockstep,realtime,processes] [--rate 1000]
        [--out bench/flame]

An existing output file is not overwritten (give another ``--out``).
"""

from __future__ import annotations

import argparse
from collections import Counter
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

RUNS = {
    'lockstep': ['--mode', 'lockstep', '--duration', '10'],
    'realtime': ['--mode', 'realtime', '--duration', '10'],
    'processes': ['--mode', 'lockstep', '--duration', '5', '--processes'],
}
LOOP_FRAMES = ('supervise (', 'spin (fara_common/ros/executor.py')
"""A sample counts as the loop's when one of its frames starts with one of these."""
IDLE_FRAMES = ('BagSink._write_loop (fara_bringup/recorder/sink.py:142)',
               'SlicedSpin.spin (', 'InProcess.spin (')
"""Leaf frames that are a thread waiting (sleep, or the executor with nothing to do: py-spy
cannot tell its native waiting from its native work, so the executor's own share is shown
apart)."""
CALLBACKS = ('_on_command', '_on_state', '_on_estimate', 'on_message', '_tick', '_watchdog',
             'publish (fara_common/ros/node_diagnostics', '_check_activation',
             '_publish_diagnostics', '_on_clock')


def summarize(raw: Path) -> str:
    """The ``.txt`` of the module docstring from py-spy's ``--format raw`` output."""
    loop = 0
    executor = 0
    selfs: Counter[str] = Counter()
    callbacks: Counter[str] = Counter()
    for line in raw.read_text().splitlines():
        stack, _, count = line.rpartition(' ')
        if not count.isdigit():
            continue
        n, frames = int(count), stack.split(';')
        start = next((i for i, f in enumerate(frames) if f.startswith(LOOP_FRAMES)), None)
        if start is None:
            continue
        frames = frames[start:]
        loop += n
        leaf = frames[-1]
        if leaf.startswith(IDLE_FRAMES):
            executor += n
            continue
        selfs[leaf] += n
        cb = next((f for f in frames if any(c in f for c in CALLBACKS)), None)
        if cb is not None:
            callbacks[cb.split(' (')[0]] += n
    if not loop:
        return 'no sample inside the loop (py-spy failed to sample: see its output)\n'
    lines = [f'{loop} samples inside the loop; the executor itself (native: waiting and '
             f'dispatching, not told apart by py-spy): {100 * executor / loop:.1f} %', '',
             'per callback (inclusive):']
    lines += [f'  {100 * v / loop:5.1f} %  {k}' for k, v in callbacks.most_common(15)]
    lines += ['', 'per function (self):']
    lines += [f'  {100 * v / loop:5.1f} %  {k}' for k, v in selfs.most_common(30)]
    return '\n'.join(lines) + '\n'


def record(mode: str, out: Path, rate: int, tmp: Path) -> None:
    svg, txt = out / f'{mode}.svg', out / f'{mode}.txt'
    for path in (svg, txt):
        if path.exists():
            raise SystemExit(f'flame.py: {path} exists; give another --out')
    pyspy = shutil.which('py-spy') or str(Path(sys.executable).with_name('py-spy'))
    fara = str(Path(sys.executable).with_name('fara'))
    cmd = [fara, 'run', '--controller', 'proposed', *RUNS[mode], '--isolated',
           '--bag', str(tmp / f'bag_{mode}')]
    sub = ['--subprocesses'] if mode == 'processes' else []
    raw = tmp / f'{mode}.raw'
    for fmt, path in (('flamegraph', svg), ('raw', raw)):
        if fmt == 'raw':  # a second run: py-spy writes one format per recording
            cmd[-1] = str(tmp / f'bag_{mode}_raw')
        subprocess.run([pyspy, 'record', '-r', str(rate), '-f', fmt, '-o', str(path), *sub,
                        '--', *cmd], check=True, stdout=subprocess.DEVNULL)
    txt.write_text(f'py-spy record -r {rate} {" ".join(sub)} -- fara run {" ".join(cmd[2:-2])}'
                   f'\n\n{summarize(raw)}')
    print(f'{mode}: {svg}, {txt}', flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--modes', default='lockstep,realtime,processes')
    parser.add_argument('--rate', type=int, default=1000, help='samples per second')
    parser.add_argument('--out', type=Path, default=Path(__file__).with_name('flame'))
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    args.out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix='fara-flame-'))
    for mode in args.modes.split(','):
        if mode not in RUNS:
            raise SystemExit(f'flame.py: unknown mode {mode!r} (one of {", ".join(RUNS)})')
        record(mode, args.out, args.rate, tmp)


if __name__ == '__main__':
    main()
