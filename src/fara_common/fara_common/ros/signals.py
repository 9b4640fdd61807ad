"""SIGINT and SIGTERM as a stop request, never as an exception inside a callback.

Python's default SIGINT handler raises ``KeyboardInterrupt`` wherever the main thread happens
to be, which inside a callback that the EventsExecutor's C++ code called ends as
``RuntimeError: Unable to convert call argument``; rclpy's own handlers (``rclpy.init`` on the
default context) shut the context down from another thread while callbacks may still publish
("publisher's context is invalid"), and SIGTERM without any handler kills the process before
a bag is closed. Instead, :class:`StopRequest` installs handlers for both signals that only
record the first one; the owner's loop looks at :attr:`StopRequest.signum` between two
``spin_once`` calls and shuts down in order, on its own thread. Further signals during that
shutdown are recorded and ignored.

:func:`die_with_parent` makes a child process receive SIGTERM when its parent dies, even by
SIGKILL (Linux ``prctl(PR_SET_PDEATHSIG)``), so ``fara run --processes`` never leaves a node
running. Exit status convention of the ``fara`` commands: 128 + the signal number (130 for
SIGINT, 143 for SIGTERM) when a run was cut short; a node executable asked to stop exits 0.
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

SIGNALS = (signal.SIGINT, signal.SIGTERM)
PARENT_PID_ENV = 'FARA_PARENT_PID'
"""Set by a supervisor to its pid in a child's environment: the child calls
:func:`die_with_parent`."""
_PR_SET_PDEATHSIG = 1


class Interrupted(Exception):  # noqa: N818 - it is an event, not an error
    """A run was stopped by a signal (raised by the supervising loop, not by the handler)."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(f'interrupted by {signal.Signals(self.signum).name}')

    @property
    def exit_status(self) -> int:
        """128 + signal number: 130 for SIGINT, 143 for SIGTERM (shell convention)."""
        return 128 + self.signum


class StopRequest:
    """Context manager: while active, SIGINT and SIGTERM only set :attr:`signum`.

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
        """Install the handlers, then unblock both signals (a supervisor starts its children
        with them blocked, :func:`blocked_signals`, so that one sent while the child is still
        importing waits for these handlers instead of raising KeyboardInterrupt)."""
        if threading.current_thread() is threading.main_thread() and not self._old:
            for s in SIGNALS:
                self._old[s] = signal.signal(s, self._handle)
            signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
        return self

    def restore(self) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)
        self._old.clear()

    def __enter__(self) -> StopRequest:
        return self.install()

    def __exit__(self, *exc: object) -> None:
        self.restore()


@contextmanager
def blocked_signals() -> Iterator[None]:
    """Block SIGINT and SIGTERM in this thread for the duration (pending ones are delivered on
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
