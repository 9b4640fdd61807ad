"""The entry point of a command-line program of the suite (``fara``, ``fara_analyze``): an
error a user can fix is one line on stderr and exit status 2, never a traceback. From the
program's first line on, SIGINT, SIGTERM and SIGHUP end it with one line and 128 + the signal
number, whatever it is doing (importing the sub-commands, reading a bag, drawing figures; a
ROS run stops its nodes first: :mod:`fara_common.cli.interrupts`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Collection, Sequence
import os
import signal
import sys

from fara_common.cli.interrupts import Signals, install, raise_on_signals
from fara_common.errors import FaraError
from fara_common.ros.signals import Interrupted


def run_program(prog: str, build_parser: Callable[[], argparse.ArgumentParser],
                argv: Sequence[str] | None = None, commands: Collection[str] = ()) -> int:
    """Parse ``argv`` with ``build_parser()`` and run ``args.func(args)``; the exit status.
    The error lines name the program ``prog``, or ``prog COMMAND`` once ``argv`` names one of
    ``commands`` (``fara analyze``).

    With ``argv`` (called from Python) the caller's signal handlers come back at the end.
    Without it, it is the process's own command: once it has ended and its output is flushed,
    a signal during the interpreter's exit ends the process at once with the command's exit
    status, not the signal's."""
    if argv is not None:
        with raise_on_signals() as signals:
            return _run(prog, build_parser, list(argv), commands, signals)
    signals, _ = install()
    try:
        status = _run(prog, build_parser, sys.argv[1:], commands, signals)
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


def _run(prog: str, build_parser: Callable[[], argparse.ArgumentParser], argv: list[str],
         commands: Collection[str], signals: Signals) -> int:
    command = next((a for a in argv if not a.startswith('-')), None)
    name = f'{prog} {command}' if command in commands else prog
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except FaraError as exc:
        signals.disarm()
        print(f'{name}: error: {exc}', file=sys.stderr)
        return 2
    except Interrupted as exc:  # a ROS run was stopped in order; elsewhere: nothing to stop
        signals.disarm()
        print(f'{name}: {exc}', file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:  # a library's own SIGINT handler; not ours
        signals.disarm()
        print(f'{name}: interrupted', file=sys.stderr)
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
        print(f'{name}: {cause}', file=sys.stderr)
        return cause.exit_status
