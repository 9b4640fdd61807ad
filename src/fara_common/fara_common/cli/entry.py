"""The entry point of a command-line program of the suite (``fara``, ``fara_analyze``): an
error a user can fix is one line on stderr and exit status 2, never a traceback; SIGINT and
SIGTERM end it with one line and 128 + the signal number."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
import os
import signal
import sys

from fara_common.errors import FaraError
from fara_common.ros.signals import Interrupted


def run_program(name: Callable[[argparse.Namespace], str],
                build_parser: Callable[[], argparse.ArgumentParser],
                argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` with ``build_parser()`` and run ``args.func(args)``; the exit status.
    ``name(args)`` is how the error lines name the program (``fara analyze``)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except FaraError as exc:
        print(f'{name(args)}: error: {exc}', file=sys.stderr)
        return 2
    except Interrupted as exc:  # SIGINT/SIGTERM during a ROS run: stopped in order
        print(f'{name(args)}: {exc}', file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print(f'{name(args)}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:  # `fara analyze ... | head`: the reader left; no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
