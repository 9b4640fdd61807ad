"""``fara``: the command-line entry point of the suite.

Each sub-command lives in its own module under :mod:`fara_bringup.commands` with
``add_parser(subparsers)`` and ``run(args) -> int``. Errors a user can fix (a bad path, a bad
value) end with one line on stderr and exit status 2; no traceback. A ROS run cut short by
SIGINT or SIGTERM stops its nodes in order, closes its bag and exits 128 + the signal number
(130, 143).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import importlib
import os
import signal
import sys

from fara_common import __version__
from fara_common.errors import FaraError
from fara_common.ros.signals import Interrupted

COMMANDS = ('offline', 'run', 'compare', 'analyze', 'study')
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
    for name in COMMANDS:
        importlib.import_module(f'fara_bringup.commands.{name}').add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``fara``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except FaraError as exc:
        print(f'fara {args.command}: error: {exc}', file=sys.stderr)
        return 2
    except Interrupted as exc:  # SIGINT/SIGTERM during a ROS run: stopped in order
        print(f'fara {args.command}: {exc}', file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print(f'fara {args.command}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:  # `fara analyze ... | head`: the reader left; no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == '__main__':
    sys.exit(main())
