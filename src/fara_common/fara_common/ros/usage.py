"""``--help`` for the node executables: what the node does and every parameter it declares.

``ros2 run <pkg> <exe> --help`` would otherwise just start the node (rclpy ignores it). Only
arguments before ``--ros-args`` are looked at, so ROS arguments are never misread.
"""

from __future__ import annotations

from collections.abc import Sequence
import sys

from fara_common.parameters import ParamSpec


def user_args(argv: Sequence[str] | None) -> list[str]:
    """The arguments before ``--ros-args`` (program name excluded)."""
    args = list(sys.argv[1:] if argv is None else argv[1:])
    return args[:args.index('--ros-args')] if '--ros-args' in args else args


def exit_on_help(argv: Sequence[str] | None, name: str, doc: str,
                 specs: Sequence[ParamSpec], node_name: str | None = None) -> None:
    """Print the usage of executable ``name`` (node ``node_name``, default ``name``) and exit 0
    if ``-h``/``--help`` was asked for."""
    if not {'-h', '--help'} & set(user_args(argv)):
        return
    summary = (doc or '').strip()
    lines = [f'usage: {name} [--ros-args --params-file FILE -p NAME:=VALUE ...]', '', summary,
             '', f'parameters (ros2 param describe /{node_name or name} NAME for ranges):']
    width = max((len(s.name) for s in specs), default=0)
    for s in specs:
        lines.append(f'  {s.name:<{width}}  default {s.default!r}: {s.full_description}')
    print('\n'.join(lines))
    raise SystemExit(0)
