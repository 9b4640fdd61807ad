"""SIGINT, SIGTERM and SIGHUP as a stop request, never as an exception inside a callback.

Python's default SIGINT handler raises ``KeyboardInterrupt`` wherever the main thread happens
to be, which inside a callback that the EventsExecutor's C++ code called ends as
``RuntimeError: Unable to convert call argument``; rclpy's own handlers (``rclpy.init`` on the
default context) shut the context down from another thread while callbacks may still publish
("publisher's context is invalid"), and SIGTERM without any handler kills the process before
a bag is closed. Instead, :class:`StopRequest` installs handlers for these signals that only
record the first one; the owner's loop looks at :attr:`StopRequest.signum` between two
``spin_once`` calls and shuts down in order, on its own thread. Further signals during that
shutdown are recorded and ignored.

SIGHUP (the terminal or ssh session that started the command was closed) is handled exactly
like SIGTERM, exit status 129. SIGQUIT (Ctrl-\\) is left at its default: it ends the process at
once, without any cleanup, with a core dump where the system keeps them (exit status 131): a
bag being written is left without its ``metadata.yaml`` and MCAP footer (``fara analyze``
still reads every complete message of it, with a warning) and temporary files stay. It is
the way to stop a command that does not stop on SIGINT.

:class:`Interrupted` derives from ``BaseException``, like ``KeyboardInterrupt``: no ``except
Exception`` (a decoder's, a library's) can take it for an error of its own, so an interrupt is
never counted as a bad message or turned into a result.

:func:`die_with_parent` makes a child process receive SIGTERM when its parent dies, even by
SIGKILL (Linux ``prctl(PR_SET_PDEATHSIG)``), so ``fara run --processes`` never leaves a node
running. Exit status convention of the ``fara`` commands: 128 + the signal number (130 for
SIGINT, 143 for SIGTERM, 129 for SIGHUP) when a command was cut short; a node executable asked
to stop exits 0.
No ROS import here.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
import ctypes
import os
import signal
import threading
from types import FrameType
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
"""The signals that stop a fara command or node in order (SIGHUP like SIGTERM)."""
PARENT_PID_ENV = 'FARA_PARENT_PID'
"""Set by a supervisor to its pid in a child's environment: the child calls
:func:`die_with_parent`."""
_PR_SET_PDEATHSIG = 1


class Interrupted(BaseException):  # noqa: N818 - it is an event, not an error
    """A command was stopped by a signal (raised by a supervising loop between two spins, or
    by :func:`fara_common.cli.interrupts.raise_on_signals`' handler outside a ROS run). A
    ``BaseException``, so that no ``except Exception`` takes it (module docstring)."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(f'interrupted by {signal.Signals(self.signum).name}')

    @property
    def exit_status(self) -> int:
        """128 + signal number: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP (shell
        convention)."""
        return 128 + self.signum


def restore_handlers(old: dict[int, Any], taken: int | None) -> None:
    """Put the signal handlers ``old`` back. If a signal was ``taken`` meanwhile (the caller
    will raise :class:`Interrupted` for it), a handler put back that has a ``taken(signum)``
    method is told so (the handler of :func:`fara_common.cli.interrupts.raise_on_signals`: it then
    raises no second :class:`Interrupted` during the cleanup that follows)."""
    for s, handler in old.items():
        signal.signal(s, handler)
    if taken is not None:
        for handler in {id(h): h for h in old.values()}.values():
            note = getattr(handler, 'taken', None)
            if callable(note):
                note(taken)


class StopRequest:
    """Context manager: while active, SIGINT, SIGTERM and SIGHUP only set :attr:`signum`.

    Outside the main thread (where Python cannot install handlers) it does nothing and
    :attr:`signum` stays None.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def check(self) -> None:
        """Raise :class:`Interrupted` if a signal came."""
        if self.signum is not None:
            raise Interrupted(self.signum)

    def install(self) -> StopRequest:
        """Install the handlers, then unblock the signals (a supervisor starts its children
        with them blocked, :func:`blocked_signals`, so that one sent while the child is still
        importing waits for these handlers instead of raising KeyboardInterrupt)."""
        if threading.current_thread() is threading.main_thread() and not self._old:
            for s in SIGNALS:
                self._old[s] = signal.signal(s, self._handle)
            signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
        return self

    def restore(self) -> None:
        """Put the earlier handlers back (:func:`restore_handlers`: a signal recorded here is
        one the owner raises :class:`Interrupted` for, see :meth:`check`)."""
        old, self._old = self._old, {}
        restore_handlers(old, self.signum)

    def __enter__(self) -> StopRequest:
        return self.install()

    def __exit__(self, *exc: object) -> None:
        self.restore()


@contextmanager
def blocked_signals() -> Iterator[None]:
    """Block :data:`SIGNALS` in this thread for the duration (pending ones are delivered on
    exit). A child process started meanwhile inherits the mask across ``exec`` and unblocks
    them once its :class:`StopRequest` handlers are in place."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def die_with_parent(sig: int = signal.SIGTERM) -> bool:
    """If ``$FARA_PARENT_PID`` is set: ask the kernel to send ``sig`` to this process when the
    parent dies (Linux; a no-op elsewhere). Returns False if the parent is already gone (the
    caller should stop at once), else True."""
    parent = os.environ.get(PARENT_PID_ENV)
    if not parent:
        return True
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: nothing to set
        return True
    # The parent may have died before prctl: then we were re-parented already.
    return str(os.getppid()) == parent
