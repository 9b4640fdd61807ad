"""SIGINT and SIGTERM for the commands that are not inside a ROS run (analysis, reports).

Inside a ROS run :class:`fara_common.ros.signals.StopRequest` only records a signal and the
run stops itself in order; there no exception may be raised in a callback. Outside one (reading
bags, drawing figures, writing a report) nothing needs an orderly stop, only the cleanup of
what the command was writing. :func:`raise_on_signals` makes the first SIGINT or SIGTERM raise
:class:`~fara_common.ros.signals.Interrupted` in the main thread (SIGTERM would otherwise kill
the process with no message and leave its temporary files); later signals are ignored, so the
cleanup that follows runs to its end. A ROS run started meanwhile installs its own handlers and
puts these back when it ends. No ROS import here.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
import signal
import threading
from types import FrameType
from typing import Any

from fara_common.ros.signals import SIGNALS, Interrupted


class Signals:
    """The handler of :func:`raise_on_signals`."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.armed = True

    def disarm(self) -> None:
        """From now on signals are ignored (call it before cleaning up after an exception:
        the first signal may have been taken by a ROS run's own handlers)."""
        self.armed = False

    def __call__(self, signum: int, _frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum
            if self.armed:
                raise Interrupted(signum)


@contextmanager
def raise_on_signals() -> Iterator[Signals]:
    """While active (main thread only), the first SIGINT/SIGTERM raises Interrupted."""
    handler = Signals()
    if threading.current_thread() is not threading.main_thread():
        yield handler
        return
    old: dict[int, Any] = {s: signal.signal(s, handler) for s in SIGNALS}
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
    try:
        yield handler
    finally:
        for s, h in old.items():
            signal.signal(s, h)
