"""Signal every node of a realtime run at once, many times over: how often does one not stop
(not a test; the test suite's test_all_nodes_signalled_at_once_under_load is one round).

Each round starts the four node executables as ``fara run --processes`` would (realtime, the
plant's 1 kHz loop thread publishing), opens the run's gate from here, lets the loop run
``--hold`` s, then sends ``--signal`` to every node at the same moment, as a launch file's
Ctrl-C or systemd does. A node must exit 0 within ``--timeout`` s with no traceback, and the
bag must be closed (``metadata.yaml``). A node that has not stopped is asked for its threads'
stacks (SIGUSR1: faulthandler; and the native ones with gdb, where installed), then killed; its
output is kept under ``--keep``. At the end:
rounds, failures by kind, the rate, and the time a node took to stop (largest per node).

    .venv/bin/python bench/sigterm_soak.py [--rounds 100] [--signal TERM] [--hold 3]
        [--keep /tmp/soak] [--load 0]

``--load N`` runs N busy loops beside (the CI machine was loaded when the plant hung once).
"""

from __future__ import annotations

import argparse
from collections import Counter
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from process_output import FAILURE_SIGNS, Output  # noqa: E402 - the signal tests' reader


def native_stacks(pid: int) -> str:
    """Every thread's native stack of a live process (gdb, if installed; the DDS threads a
    Python stack does not show)."""
    gdb = shutil.which('gdb')
    if gdb is None:
        return '(no gdb)'
    try:
        return subprocess.run([gdb, '-p', str(pid), '-batch', '-ex', 'thread apply all bt'],
                              capture_output=True, text=True, timeout=60).stdout
    except subprocess.TimeoutExpired:
        return '(gdb timed out)'


def one_round(sig: int, hold_s: float, timeout_s: float, work: Path) -> tuple[str | None, dict,
                                                                            dict[str, str]]:
    """(failure kind or None, seconds each node took to stop, each node's output)."""
    import rclpy
    from rclpy.context import Context

    from fara_bringup.bringup import RunRequest
    from fara_bringup.bringup.gate import open_gate
    from fara_bringup.bringup.processes import start_node_process
    from fara_bringup.domains import lease_domain
    from fara_bringup.registry import NODES

    bag = work / 'bag'
    lease = lease_domain()
    req = RunRequest('proposed', 'realtime', 60.0, bag, domain_id=lease.domain_id)
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id))
    procs: dict[str, subprocess.Popen] = {}
    outputs: dict[str, Output] = {}
    stopped: dict[str, float] = {}
    native: dict[str, str] = {}
    failure = None
    context = Context()
    rclpy.init(context=context, domain_id=lease.domain_id)
    gate = None
    try:
        for info in NODES:
            procs[info.stem] = p = start_node_process(req, info.stem, env,
                                                      stdout=subprocess.PIPE,
                                                      stderr=subprocess.STDOUT, text=True)
            outputs[info.stem] = Output(p.stdout)
        gate, _ = open_gate(context)
        end = time.monotonic() + 120
        while time.monotonic() < end and not (outputs['plant'].has('plant running in realtime')
                                              and outputs['recorder'].has('recording')):
            time.sleep(0.05)
        if time.monotonic() >= end:
            failure = 'did not start'
        else:
            time.sleep(hold_s)
            sent = time.monotonic()
            for p in procs.values():
                os.kill(p.pid, sig)
            while len(stopped) < len(procs) and time.monotonic() < sent + timeout_s:
                for stem, p in procs.items():
                    if stem not in stopped and p.poll() is not None:
                        stopped[stem] = time.monotonic() - sent
                time.sleep(0.01)
            for stem, p in procs.items():
                if stem not in stopped:
                    os.kill(p.pid, signal.SIGUSR1)  # its Python threads' stacks
                    time.sleep(1.0)
                    native[stem] = native_stacks(p.pid)
                    failure = failure or f'{stem} did not stop within {timeout_s:g} s'
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        if gate is not None:
            gate.destroy_node()
        context.try_shutdown()
        lease.release()
    texts = {stem: o.text() + (f'\n--- native stacks (gdb) ---\n{native[stem]}'
                               if stem in native else '') for stem, o in outputs.items()}
    if failure is None:
        for stem, p in procs.items():
            if p.returncode != 0:
                failure = f'{stem} exited {p.returncode}'
            elif any(s in texts[stem] for s in FAILURE_SIGNS):
                failure = f'{stem}: ' + next(s for s in FAILURE_SIGNS if s in texts[stem])
            if failure:
                break
    if failure is None and not (bag / 'metadata.yaml').is_file():
        failure = 'bag not closed'
    return failure, stopped, texts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rounds', type=int, default=100)
    parser.add_argument('--signal', default='TERM', choices=('TERM', 'INT', 'HUP'))
    parser.add_argument('--hold', type=float, default=3.0, metavar='S',
                        help='seconds the loop runs before the signal (default 3)')
    parser.add_argument('--timeout', type=float, default=30.0, metavar='S',
                        help='seconds a node may take to stop (default 30)')
    parser.add_argument('--keep', type=Path, default=None, metavar='DIR',
                        help='keep the output of every failed round here')
    parser.add_argument('--load', type=int, default=0, metavar='N',
                        help='busy loops beside the nodes (default 0)')
    args = parser.parse_args()
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='fara-soak-log-'))
    sig = getattr(signal, f'SIG{args.signal}')
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
            for _ in range(args.load)]
    failures: Counter[str] = Counter()
    slowest: dict[str, float] = {}
    start = time.monotonic()
    try:
        for n in range(1, args.rounds + 1):
            work = Path(tempfile.mkdtemp(prefix='fara-soak-'))
            try:
                failure, stopped, texts = one_round(sig, args.hold, args.timeout, work)
            finally:
                shutil.rmtree(work, ignore_errors=True)
            for stem, s in stopped.items():
                slowest[stem] = max(slowest.get(stem, 0.0), s)
            if failure is not None:
                failures[failure] += 1
                if args.keep is not None:
                    out = args.keep / f'round{n:03d}'
                    out.mkdir(parents=True, exist_ok=True)
                    for stem, text in texts.items():
                        (out / f'{stem}.log').write_text(text)
            print(f'round {n}/{args.rounds}: {failure or "ok"} (stopped in '
                  + ', '.join(f'{k} {v:.2f} s' for k, v in stopped.items()) + ')', flush=True)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    total = sum(failures.values())
    print(f'\n{args.rounds} rounds of SIG{args.signal} to all four nodes after {args.hold:g} s '
          f'of realtime ({args.load} busy loops beside), {time.monotonic() - start:.0f} s: '
          f'{total} failed ({100 * total / args.rounds:.1f} %)')
    for kind, count in failures.most_common():
        print(f'  {count:4d}  {kind}')
    print('  slowest stop per node: '
          + ', '.join(f'{k} {v:.2f} s' for k, v in sorted(slowest.items())))


if __name__ == '__main__':
    main()
