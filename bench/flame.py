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
``processes`` (lockstep, four processes, 20 s simulated): py-spy is attached to each node's
process once the run is stepping (``py-spy record --pid`` for ``--attach-s`` s; its
``--subprocesses`` recorded only ``fara run`` here, not the nodes it starts), giving
``processes_<node>.svg`` and one ``processes.txt`` with a section per node (the monitor of
``fara run`` itself is not sampled). Sampling at ``--rate`` Hz stops the process for each
sample (py-spy's default, blocking), so the run is slower than without py-spy and a realtime
run falls behind more: the graphs give shares, not times (bench/step_cost.py measures times).
py-spy leaves out the samples of a thread it sees idle (its default, without ``--idle``), so a
loop that mostly waits (realtime) has few samples. Time inside rclpy's native executor (its
waiting and its dispatching, which py-spy cannot tell apart) is one line of the ``.txt``,
counted in the loop's samples; the functions are summed over their lines.

    .venv/bin/python bench/flame.py [--modes lockstep,realtime,processes] [--rate 1000]
        [--out bench/flame]

An existing output file is not overwritten (give another ``--out``).
"""

from __future__ import annotations

import argparse
from collections import Counter
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

RUNS = {
    'lockstep': ['--mode', 'lockstep', '--duration', '10'],
    'realtime': ['--mode', 'realtime', '--duration', '10', '--min-real-time-factor', '0'],
    'processes': ['--mode', 'lockstep', '--duration', '20', '--processes'],
}
NODE_EXES = ('fara_plant', 'fara_observer', 'fara_controller', 'fara_recorder')
"""The node executables ``fara run --processes`` starts (found among its children)."""
LOOP_FRAMES = ('supervise (', 'spin (fara_common/ros/executor.py')
"""A sample counts as the loop's when one of its frames starts with one of these."""
EXECUTOR_FRAMES = ('SlicedSpin.spin (', 'InProcess.spin (')
"""Leaf frames inside rclpy's native executor: its waiting and its dispatching, which py-spy
cannot tell apart; their share is shown on its own line, not per function."""
LINE = re.compile(r':\d+\)$')
"""The line number of a frame (``name (file:line)``): a function's samples are summed over its
lines."""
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
        if leaf.startswith(EXECUTOR_FRAMES):
            executor += n
            continue
        selfs[LINE.sub(')', leaf)] += n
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


def _node_pids(parent: int) -> dict[str, int]:
    """``{executable: pid}`` of the node processes that are children of ``parent``."""
    found = {}
    for proc in Path('/proc').iterdir():
        if not proc.name.isdigit():
            continue
        try:
            status = (proc / 'status').read_text()
            cmd = (proc / 'cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        ppid = next((int(line.split()[1]) for line in status.splitlines()
                     if line.startswith('PPid:')), -1)
        if ppid != parent:
            continue
        for exe in NODE_EXES:
            if any(Path(c.decode(errors='replace')).name == exe for c in cmd[:3]):
                found[exe] = int(proc.name)
    return found


def record_processes(out: Path, rate: int, tmp: Path, attach_s: float) -> None:
    """Mode ``processes``: py-spy attached to every node process of one run per format."""
    paths = [out / f'processes_{exe}.svg' for exe in NODE_EXES] + [out / 'processes.txt']
    for path in paths:
        if path.exists():
            raise SystemExit(f'flame.py: {path} exists; give another --out')
    pyspy = shutil.which('py-spy') or str(Path(sys.executable).with_name('py-spy'))
    fara = str(Path(sys.executable).with_name('fara'))
    sections = []
    for fmt in ('flamegraph', 'raw'):
        cmd = [fara, 'run', '--controller', 'proposed', *RUNS['processes'], '--isolated',
               '--bag', str(tmp / f'bag_processes_{fmt}')]
        run = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            end = time.monotonic() + 60.0
            pids: dict[str, int] = {}
            while len(pids) < len(NODE_EXES) and time.monotonic() < end:
                time.sleep(0.5)
                pids = _node_pids(run.pid)
            if len(pids) < len(NODE_EXES):
                raise SystemExit(f'flame.py: found only {", ".join(pids) or "no node"} '
                                 'among the children of fara run')
            time.sleep(8.0)  # start-up and discovery: the loop is stepping by now
            spies = {}
            for exe, pid in pids.items():
                path = (out / f'processes_{exe}.svg' if fmt == 'flamegraph'
                        else tmp / f'processes_{exe}.raw')
                spies[exe] = (path, subprocess.Popen(
                    [pyspy, 'record', '-r', str(rate), '-d', f'{attach_s:g}', '-f', fmt,
                     '-o', str(path), '--pid', str(pid)], stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL))
            for exe, (path, spy) in spies.items():
                if spy.wait() != 0:
                    raise SystemExit(f'flame.py: py-spy failed on {exe}')
                if fmt == 'raw':
                    sections.append(f'## {exe} (pid {pids[exe]})\n\n{summarize(path)}')
            run.wait(timeout=600)
        finally:
            if run.poll() is None:
                run.send_signal(signal.SIGINT)
                run.wait(timeout=60)
    (out / 'processes.txt').write_text(
        f'py-spy record -r {rate} -d {attach_s:g} --pid <each node> (attached 8 s after the '
        f'nodes started) during fara run --controller proposed {" ".join(RUNS["processes"])}'
        '\n\n' + '\n'.join(sections))
    print(f'processes: {out}/processes_*.svg, {out / "processes.txt"}', flush=True)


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
    parser.add_argument('--attach-s', type=float, default=6.0,
                        help='processes mode: seconds py-spy samples each node')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    args.out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix='fara-flame-'))
    for mode in args.modes.split(','):
        if mode not in RUNS:
            raise SystemExit(f'flame.py: unknown mode {mode!r} (one of {", ".join(RUNS)})')
        if mode == 'processes':
            record_processes(args.out, args.rate, tmp, args.attach_s)
        else:
            record(mode, args.out, args.rate, tmp)


if __name__ == '__main__':
    main()
