"""SIGINT, SIGTERM and SIGHUP for the commands outside a ROS run (start-up, analysis, reports).

Inside a ROS run :class:`fara_common.ros.signals.StopRequest` only records a signal and the
run stops itself in order; there no exception may be raised in a callback. Outside one (the
imports of a command, reading bags, drawing figures, writing a report) nothing needs an
orderly stop, only the cleanup of what the command was writing. :func:`raise_on_signals` makes
the first of :data:`~fara_common.ros.signals.SIGNALS` raise
:class:`~fara_common.ros.signals.Interrupted` in the main thread (SIGTERM would otherwise kill
the process with no message and leave its temporary files, SIGINT print a ``KeyboardInterrupt``
traceback); later signals are ignored, so the cleanup that follows runs to its end. An
Interrupted that Python or a library drops (raised inside a finalizer, or taken for an error of
the library's own) is raised again (:meth:`Signals.unraisable`, :meth:`Signals._until_caught`).
The entry point of ``fara`` and ``fara_analyze`` (:func:`fara_common.cli.entry.run_program`)
installs it on its first line, before
the sub-commands are imported, and keeps it to the end of the process (:meth:`Signals.finish`);
a command that uses it again gets the same handler. A ROS run
(or a study's runner) started meanwhile installs its own handlers and puts these back when it
ends, telling them whether it took a signal (``taken``: then none raises a second
Interrupted). No ROS import here.
"""

from __future__ import annotations

import atexit
from collections.abc import Callable, Iterator
from contextlib import contextmanager
import os
import signal
import sys
import threading
import time
from types import FrameType
from typing import Any

from fara_common.ros.signals import SIGNALS, Interrupted

RESEND_S = 1.0
"""An Interrupted not caught by fara's entry point (or a command's own handler) within this
time has been taken by a library for an error of its own: its signal is sent again (s)."""
RESEND_DELAY_S = 0.001
"""How long after an Interrupted was dropped in a finalizer its signal is sent again (s)."""


class Signals:
    """The handler of :func:`raise_on_signals`. Whoever catches the Interrupted it raises
    calls :meth:`disarm` (``fara``'s entry point does)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.armed = True
        self.previous_hook: Callable[[Any], object] = sys.unraisablehook
        self._watch: threading.Thread | None = None
        self._dropped = threading.Event()
        self.exit_status: int | None = None
        """Set by :meth:`finish`: the command is done, a signal ends the process with it."""

    def finish(self, status: int) -> None:
        """The command has ended with ``status`` and its output is flushed: a signal from now
        on, while the interpreter exits, ends the process at once with that status (instead of
        the signal's default: SIGTERM killed a run that had printed its success, 143). From
        the interpreter's ``atexit`` on the signals are ignored (it puts SIG_DFL back for a
        Python handler before it frees the modules, which can take a while, but leaves
        SIG_IGN)."""
        self.exit_status = status
        atexit.register(_ignore_signals)

    def disarm(self) -> None:
        """From now on signals are ignored (call it before cleaning up after an exception:
        the first signal may have been taken by a ROS run's own handlers)."""
        self.armed = False

    def taken(self, signum: int) -> None:
        """A ROS run's or a runner's handlers took ``signum`` (they raise Interrupted for
        it): ignore the signals that follow (:func:`fara_common.ros.signals.restore_handlers`)."""
        if self.signum is None:
            self.signum = signum
        self.armed = False

    def unraisable(self, unraisable: Any) -> None:
        """``sys.unraisablehook`` while installed: Python drops an exception raised inside a
        finalizer or a weakref callback (which the garbage collector may be running when the
        signal comes) with an "Exception ignored" line. An :class:`Interrupted` dropped so is
        not printed: its signal is sent again at once (:meth:`_until_caught`). Anything else
        goes to the hook that was there before."""
        if isinstance(unraisable.exc_value, Interrupted) and self.armed:
            self._dropped.set()
            return
        self.previous_hook(unraisable)

    def __call__(self, signum: int, _frame: FrameType | None) -> None:
        if self.exit_status is not None:
            os._exit(self.exit_status)
        if self.signum is None:
            self.signum = signum
            if self.armed:
                if self._watch is None or not self._watch.is_alive():
                    self._watch = threading.Thread(target=self._until_caught, args=(signum,),
                                                   name='fara-interrupt', daemon=True)
                    self._watch.start()
                raise Interrupted(signum)

    def _until_caught(self, signum: int) -> None:
        """Until the Interrupted just raised is caught (the catcher disarms this handler):
        if it was dropped in a finalizer, or has not been caught within :data:`RESEND_S` (a
        library took it for an error of its own, e.g. an extension module's import that it
        cut short raised ImportError "initialization failed", which a fallback took), send
        the signal to this process again. Sent from this thread a moment later, its handler
        runs when the main thread is back in the code the finalizer interrupted; if a ROS run
        has started meanwhile, its own handler takes it as the stop request it is."""
        self._dropped.wait(RESEND_S)
        self._dropped.clear()
        time.sleep(RESEND_DELAY_S)
        if not self.armed or self.exit_status is not None:
            return
        self.signum = None  # the next one raises again (and watches again)
        os.kill(os.getpid(), signum)


def install() -> tuple[Signals, dict[int, Any]]:
    """Install a :class:`Signals` handler for :data:`SIGNALS` (main thread only); returns it
    and the handlers it replaced (none if one was installed already: it is returned)."""
    current = signal.getsignal(signal.SIGINT)
    if isinstance(current, Signals):
        return current, {}
    handler = Signals()
    if threading.current_thread() is not threading.main_thread():
        return handler, {}
    old = {s: signal.signal(s, handler) for s in SIGNALS}
    sys.unraisablehook = handler.unraisable
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)
    return handler, old


def _ignore_signals() -> None:
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)


@contextmanager
def raise_on_signals() -> Iterator[Signals]:
    """While active (main thread only), the first of SIGINT, SIGTERM and SIGHUP raises
    Interrupted. Inside another one it yields that one's handler and changes nothing."""
    handler, old = install()
    try:
        yield handler
    finally:
        if old:  # ours: nothing is raised or sent again once the caller's handlers are back
            handler.disarm()
            sys.unraisablehook = handler.previous_hook
        for s, h in old.items():
            signal.signal(s, h)
