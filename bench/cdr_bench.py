"""Benchmark of the nodes' per-message CDR work (not a test): us per call, best and median of
``--rounds`` short rounds.

Times what a node does with each message's bytes, through :mod:`fara_common.ros.decode` and
:mod:`fara_common.cdr`: a JointState of joint1..3 read (a shape seen before: the layout cache),
a command read, a JointState, a command and a /clock written, a header stamp read.

    .venv/bin/python bench/cdr_bench.py [--rounds 300] [--number 2000]

``--against DIR`` also times the same work with the modules of a checkout from before
:mod:`fara_common.cdr` (DIR: its root, e.g. ``git worktree add /tmp/old <commit>``; its
``fara_common/ros/raw_joint_state.py``, ``raw_command.py``, ``raw_clock.py`` and
``messages.raw_stamp_ns``, loaded from their files), interleaved with this tree's in the same
process, round by round in alternating order, and prints each ratio this / other of the best
and of the median round (a before/after on a shared machine: only the ratios mean something;
short rounds, so that a burst of load elsewhere spoils few of them).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
import importlib.util
from pathlib import Path
import statistics
import sys
import timeit
from types import ModuleType

import numpy as np

NAMES = ('joint1', 'joint2', 'joint3')
Work = dict[str, Callable[[], object]]


def _load(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _work(read_js: Callable, write_js: type, read_cmd: Callable, write_cmd: type,
          clock: Callable, stamp: Callable) -> Work:
    q, qd, tau = np.array([0.1, -0.2, 0.3]), np.array([1.0, 2.0, -3.0]), np.array([4.0, -5.0, 6.0])
    js = write_js(NAMES)
    state = js.serialize(1_234_567_890, q, qd, tau)
    cmd = write_cmd(3, 'joints')
    command = cmd.serialize(tau)
    read_js(state)  # the shape is seen once: every later read hits the layout cache
    return {
        'read JointState': lambda: read_js(state),
        'read command': lambda: read_cmd(command),
        'write JointState': lambda: js.serialize(1_234_567_890, q, qd, tau),
        'write command': lambda: cmd.serialize(tau),
        'write /clock': lambda: clock(1_234_567_890),
        'read stamp': lambda: stamp(state),
    }


def this_tree() -> Work:
    from fara_common import cdr
    from fara_common.ros.decode import command_values, joint_state_fields

    return _work(joint_state_fields, cdr.JointStateSerializer, command_values,
                 cdr.CommandSerializer, cdr.clock_bytes, cdr.stamp_ns)


def old_tree(root: Path) -> Work:
    ros = root / 'src' / 'fara_common' / 'fara_common' / 'ros'
    js = _load(ros / 'raw_joint_state.py', 'fara_bench_old_raw_joint_state')
    cmd = _load(ros / 'raw_command.py', 'fara_bench_old_raw_command')
    clock = _load(ros / 'raw_clock.py', 'fara_bench_old_raw_clock')
    messages = _load(ros / 'messages.py', 'fara_bench_old_messages')
    return _work(js.joint_state_fields, js.JointStateSerializer, cmd.command_values,
                 cmd.CommandSerializer, clock.clock_bytes, messages.raw_stamp_ns)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--rounds', type=int, default=300, help='rounds (default 300)')
    p.add_argument('--number', type=int, default=2000, help='calls per round (default 2000)')
    p.add_argument('--against', metavar='DIR', help='root of a checkout from before '
                   'fara_common.cdr: time its modules interleaved with this tree')
    args = p.parse_args()
    trees = {'this': this_tree()}
    if args.against:
        trees['other'] = old_tree(Path(args.against))
    times: dict[tuple[str, str], list[float]] = {
        (tree, what): [] for tree in trees for what in trees['this']}
    for r in range(args.rounds):
        order = list(trees) if r % 2 == 0 else list(trees)[::-1]
        for what in trees['this']:
            for tree in order:
                t = timeit.timeit(trees[tree][what], number=args.number) / args.number
                times[tree, what].append(t * 1e6)
    print(f'us per call, best | median of {args.rounds} rounds of {args.number} calls')
    for what in trees['this']:
        mine = times['this', what]
        line = f'{what:<17} this {min(mine):6.3f} | {statistics.median(mine):6.3f}'
        if 'other' in trees:
            other = times['other', what]
            line += (f'   {args.against} {min(other):6.3f} | {statistics.median(other):6.3f}'
                     f'   this / other = {min(mine) / min(other):.3f} | '
                     f'{statistics.median(mine) / statistics.median(other):.3f}')
        print(line)


if __name__ == '__main__':
    main()
