"""``fara``: the command-line entry point of the suite.

Each sub-command lives in its own module under :mod:`fara_bringup.commands` with
``add_parser(subparsers)`` and ``run(args) -> int``. Errors a user can fix (a bad path, a bad
value) end with one line on stderr and exit status 2; no traceback. SIGINT, SIGTERM or SIGHUP
at any moment end a command with one line and 128 + the signal number (130, 143, 129); a ROS
run cut short stops its nodes in order and closes its bag first
(:mod:`fara_common.ros.signals`, :mod:`fara_bringup.interrupts`).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import importlib
import os
import signal
import sys

from fara_bringup.interrupts import Signals, install, raise_on_signals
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


def interrupt_behind(exc: BaseException) -> Interrupted | None:
    """The :class:`Interrupted` an error was raised because of (its ``__cause__`` or
    ``__context__`` chain), if any: an extension module whose initialisation the interrupt cut
    short raises ImportError from it."""
    seen: set[int] = set()
    at: BaseException | None = exc
    while at is not None and id(at) not in seen:
        if isinstance(at, Interrupted):
            return at
        seen.add(id(at))
        at = at.__cause__ or at.__context__
    return None


def _name(argv: Sequence[str]) -> str:
    """``fara COMMAND`` as the error lines name it (``fara`` before a command is known)."""
    command = next((a for a in argv if not a.startswith('-')), None)
    return f'fara {command}' if command in COMMANDS else 'fara'


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``fara``; returns the exit status. From its first line on, SIGINT, SIGTERM and
    SIGHUP end it with one line and 128 + the signal number, whatever it is doing (importing
    the sub-commands, reading a bag, drawing figures; a ROS run stops its nodes first).
    Without ``argv`` it is the process's own command (the ``fara`` script): once it has
    ended and its output is flushed, a signal during the interpreter's exit ends the process
    at once with the command's exit status, not the signal's."""
    if argv is not None:  # called from Python: the caller's handlers come back at the end
        with raise_on_signals() as signals:
            return _main(list(argv), signals)
    signals, _ = install()
    try:
        status = _main(sys.argv[1:], signals)
    except SystemExit as exc:  # argparse: --help, a usage error (its lines are printed)
        status = exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 1
        if not isinstance(exc.code, int | None):
            print(exc.code, file=sys.stderr)
    signals.disarm()  # done: a signal while the output is flushed changes nothing
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BrokenPipeError:  # the reader left: what is left goes nowhere, no traceback
            os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
            status = status or 128 + signal.SIGPIPE
        except (OSError, ValueError):  # a closed stream: nothing to keep
            pass
    signals.finish(status)
    return status


def _main(argv: list[str], signals: Signals) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except FaraError as exc:
        signals.disarm()
        print(f'{_name(argv)}: error: {exc}', file=sys.stderr)
        return 2
    except Interrupted as exc:  # a ROS run was stopped in order; elsewhere: nothing to stop
        signals.disarm()
        print(f'{_name(argv)}: {exc}', file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:  # a library's own SIGINT handler; not ours
        signals.disarm()
        print(f'{_name(argv)}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:  # `fara analyze ... | head`: the reader left; no traceback
        signals.disarm()
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except Exception as exc:
        cause = interrupt_behind(exc)
        if cause is None:
            raise
        signals.disarm()  # e.g. ImportError "initialization failed" of an extension module
        print(f'{_name(argv)}: {cause}', file=sys.stderr)
        return cause.exit_status


if __name__ == '__main__':
    sys.exit(main())
