"""``fara``: the command-line entry point of the suite.

Each sub-command lives in its own module (:data:`COMMANDS`) with
``add_parser(subparsers)`` and ``run(args) -> int``. Errors a user can fix (a bad path, a bad
value) end with one line on stderr and exit status 2; no traceback. SIGINT, SIGTERM or SIGHUP
at any moment end a command with one line and 128 + the signal number (130, 143, 129); a ROS
run cut short stops its nodes in order and closes its bag first
(:mod:`fara_common.cli.entry`, :mod:`fara_common.cli.interrupts`).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import importlib
import sys

from fara_common import __version__
from fara_common.cli.entry import run_program

COMMANDS = {
    'offline': 'fara_bringup.commands.offline',
    'run': 'fara_bringup.commands.run',
    'compare': 'fara_bringup.commands.compare',
    'analyze': 'fara_analysis.command',  # also its own program, fara_analyze (no ROS)
    'study': 'fara_bringup.commands.study',
}
"""Sub-command modules, in the order ``fara --help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available sub-command."""
    parser = argparse.ArgumentParser(
        prog='fara',
        description='Fixed-time sliding-mode control with active disturbance rejection for the '
        'FARA-AT2 arm: offline loop, ROS 2 runs, bag analysis and the paper comparison.',
    )
    parser.add_argument('--version', action='version', version=f'fara {__version__}')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for module in COMMANDS.values():
        importlib.import_module(module).add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``fara``; returns the exit status (:func:`fara_common.cli.entry.run_program`)."""
    return run_program('fara', build_parser, argv, COMMANDS)


if __name__ == '__main__':
    sys.exit(main())
