"""``--help`` for the node executables: what the node does and every parameter it declares.

``ros2 run <pkg> <exe> --help`` would otherwise just start the node (rclpy ignores it). Only
arguments before ``--ros-args`` are looked at, so ROS arguments are never misread. The text is
the node module's docstring as plain text (:func:`fara_common.docstrings.plain_text`: no Sphinx
markup in a terminal) and the declared parameters, wrapped to 100 columns.
"""

from __future__ import annotations

from collections.abc import Sequence
import sys
import textwrap

from fara_common.docstrings import plain_text
from fara_common.parameters import ParamSpec

WIDTH = 100
"""Columns the parameter descriptions are wrapped to."""


def user_args(argv: Sequence[str] | None) -> list[str]:
    """The arguments before ``--ros-args`` (program name excluded)."""
    args = list(sys.argv[1:] if argv is None else argv[1:])
    return args[:args.index('--ros-args')] if '--ros-args' in args else args


def help_text(name: str, doc: str, specs: Sequence[ParamSpec],
              node_name: str | None = None) -> str:
    """The ``--help`` of executable ``name`` whose node is named ``node_name`` (default
    ``name``): the docstring as plain text, then every parameter, wrapped."""
    node = node_name or name
    lines = [f'usage: {name} [--ros-args --params-file FILE -p NAME:=VALUE ...]', '',
             plain_text((doc or '').strip(), WIDTH), '',
             f'parameters of node {node} (ranges: ros2 param describe /{node} NAME):']
    width = max((len(s.name) for s in specs), default=0)
    indent = ' ' * (width + 4)
    for s in specs:
        text = f'  {s.name:<{width}}  default {s.default!r}: {plain_text(s.full_description)}'
        lines += textwrap.wrap(text, WIDTH, subsequent_indent=indent,
                               break_long_words=False, break_on_hyphens=False)
    return '\n'.join(lines)


def exit_on_help(argv: Sequence[str] | None, name: str, doc: str,
                 specs: Sequence[ParamSpec], node_name: str | None = None) -> None:
    """Print :func:`help_text` and exit 0 if ``-h``/``--help`` was asked for."""
    if not {'-h', '--help'} & set(user_args(argv)):
        return
    print(help_text(name, doc, specs, node_name))
    raise SystemExit(0)
