"""``--help`` for the node executables: what the node does and every parameter it declares.

``ros2 run <pkg> <exe> --help`` would otherwise just start the node (rclpy ignores it). Only
arguments before ``--ros-args`` are looked at, so ROS arguments are never misread. The text is
the node module's docstring as plain text (:func:`fara_common.docstrings.plain_text`: no Sphinx
markup in a terminal) and the declared parameters, wrapped to 100 columns.
"""

from __future__ import annotations

from collections.abc import Sequence
import os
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
    ``name``; ``'a or /b'`` for an executable that runs several): the docstring as plain text,
    then every parameter, wrapped."""
    nodes = [n.strip().lstrip('/') for n in (node_name or name).split(' or ')]
    if len(nodes) == 1:
        heading = f'parameters of node {nodes[0]} (ranges: ros2 param describe /{nodes[0]} NAME):'
    else:  # an executable with several nodes (fara_control): "a or /b"
        heading = (f'parameters of nodes {", ".join(nodes[:-1])} and {nodes[-1]} (ranges: ros2 '
                   f'param describe {" or ".join(f"/{n} NAME" for n in nodes)}):')
    lines = [f'usage: {name} [--ros-args --params-file FILE -p NAME:=VALUE ...]', '',
             plain_text((doc or '').strip(), WIDTH), '', heading]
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
    try:
        print(help_text(name, doc, specs, node_name), flush=True)
    except BrokenPipeError:  # `fara_plant --help | head`: the reader left, not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    raise SystemExit(0)
