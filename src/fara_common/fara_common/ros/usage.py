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
              node_name: str | None = None, options: Sequence[tuple[str, str]] = ()) -> str:
    """The ``--help`` of executable ``name`` whose node is named ``node_name`` (default
    ``name``; ``'a or /b'`` for an executable that runs several): the usage line with
    ``options`` (``(option, what it does)`` pairs), the docstring as plain text, the options,
    then every parameter, wrapped; a parameter that several nodes declare is listed once (its
    last declaration: each node takes the same value)."""
    nodes = [n.strip().lstrip('/') for n in (node_name or name).split(' or ')]
    if len(nodes) == 1:
        heading = f'parameters of node {nodes[0]} (ranges: ros2 param describe /{nodes[0]} NAME):'
    else:  # an executable with several nodes (fara_control): "a or /b"
        heading = (f'parameters of nodes {", ".join(nodes[:-1])} and {nodes[-1]} (ranges: ros2 '
                   f'param describe {" or ".join(f"/{n} NAME" for n in nodes)}):')
    shown = ''.join(f' [{option}]' for option, _ in options)
    lines = [f'usage: {name}{shown} [--ros-args --params-file FILE -p NAME:=VALUE ...]', '',
             plain_text((doc or '').strip(), WIDTH), '']
    if options:
        width = max(len(option) for option, _ in options)
        lines.append('options:')
        for option, what in options:
            lines += textwrap.wrap(f'  {option:<{width}}  {what}', WIDTH,
                                   subsequent_indent=' ' * (width + 4))
        lines.append('')
    lines += textwrap.wrap(heading, WIDTH, break_long_words=False, break_on_hyphens=False)
    by_name = {s.name: s for s in specs}  # the last declaration of each name, in first order
    width = max((len(n) for n in by_name), default=0)
    indent = ' ' * (width + 4)
    for s in by_name.values():
        fixed = ' (read-only: fixed once the node runs)' if s.read_only else ''
        text = (f'  {s.name:<{width}}  default {s.default!r}: {plain_text(s.full_description)}'
                + fixed)
        lines += textwrap.wrap(text, WIDTH, subsequent_indent=indent,
                               break_long_words=False, break_on_hyphens=False)
    return '\n'.join(lines)


def exit_on_help(argv: Sequence[str] | None, name: str, doc: str,
                 specs: Sequence[ParamSpec], node_name: str | None = None,
                 options: Sequence[tuple[str, str]] = ()) -> None:
    """Print :func:`help_text` and exit 0 if ``-h``/``--help`` was asked for."""
    if not {'-h', '--help'} & set(user_args(argv)):
        return
    try:
        print(help_text(name, doc, specs, node_name, options), flush=True)
    except BrokenPipeError:  # `fara_plant --help | head`: the reader left, not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    raise SystemExit(0)
