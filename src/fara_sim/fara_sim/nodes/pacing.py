"""A fixed-rate loop on its own thread, scheduled against absolute monotonic deadlines.

``deadline_(k+1) = deadline_k + period``: sleeping until each absolute deadline (instead of
sleeping one period after the work) does not accumulate drift, and a tick that starts late by
less than one period is followed by the next one on the original grid.

Falling behind. A tick that starts more than one whole period after its deadline means that
deadlines were missed (the process was not scheduled, or the tick itself took too long). The
loop does not run the missed ticks back to back to catch up: it gives up the ``m`` missed
deadlines (``m = floor(lateness / period)``), runs one tick now and continues on the grid.
The owner therefore sees exactly one tick per period it actually got; for the plant this means
its simulated time is *stretched* (it advances one step per tick, never several steps with a
stale torque). Each such event counts in :attr:`FixedRateThread.stretches` and the periods given
up in :attr:`FixedRateThread.stretched_ns`.

A tick that raises ends the loop: the exception is kept in :attr:`FixedRateThread.error` and
``on_error`` (if given) is called with it from the loop thread; the owner must end loudly.

Python threads share one interpreter lock. A waking loop thread that finds the lock held by
a thread running Python code gets it only after ``sys.getswitchinterval()`` (5 ms by default),
so :func:`set_switch_interval` is applied by the owner of a realtime loop (see
:data:`SWITCH_INTERVAL_S`). No ROS import here.
"""

from __future__ import annotations

from collections.abc import Callable
import sys
import threading
import time

SWITCH_INTERVAL_S = 2e-4
"""Interpreter-lock switch interval for a process that runs a 1 kHz loop thread (s).

With CPython's default of 5 ms, a loop thread that wakes while another thread of the process
runs Python code (an executor callback, the recorder) waits up to 5 ms for the lock: five
periods. 0.2 ms bounds that wait to a fifth of a period; the cost is a lock hand-over every
0.2 ms while two threads both want to run, which is rare here."""


class LoopFault(SystemExit):
    """Raised by the owner of a loop, in its own thread, once the loop died: a ``SystemExit``,
    so that the process ends with status 1 and the message (no executor swallows it)."""

    def __init__(self, message: str) -> None:
        super().__init__(message)


def set_switch_interval(interval_s: float = SWITCH_INTERVAL_S) -> None:
    """Lower the interpreter's thread switch interval to ``interval_s`` (never raise it)."""
    if sys.getswitchinterval() > interval_s:
        sys.setswitchinterval(interval_s)


class FixedRateThread:
    """Calls ``tick()`` every ``period_ns`` (monotonic clock) on a dedicated thread.

    Counters (read from any thread; written only by the loop thread):

    * ``ticks``: ticks run;
    * ``stretches``: times the loop found itself more than one period late and gave up the
      missed deadlines; ``stretched_ns``: the time so given up (whole periods, ns);
    * ``max_late_ns``: the largest delay of a tick start behind its deadline (ns);
    * ``last_tick_ns``: monotonic time of the last tick start (ns).
    """

    def __init__(
        self,
        period_ns: int,
        tick: Callable[[], None],
        *,
        name: str = 'fixed_rate',
        on_error: Callable[[BaseException], None] | None = None,
        clock_ns: Callable[[], int] = time.monotonic_ns,
        sleep_s: Callable[[float], None] = time.sleep,
    ) -> None:
        if int(period_ns) <= 0:
            raise ValueError(f'period_ns must be > 0, got {period_ns}')
        self.period_ns = int(period_ns)
        self._tick = tick
        self._on_error = on_error
        self._clock_ns = clock_ns
        self._sleep_s = sleep_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.ticks = 0
        self.stretches = 0
        self.stretched_ns = 0
        self.max_late_ns = 0
        self.last_tick_ns: int | None = None
        self.error: BaseException | None = None

    def start(self) -> None:
        """Start ticking; the first tick is one period from now."""
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        """Stop and join the thread (idempotent)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout_s)

    @property
    def running(self) -> bool:
        """True while the thread runs."""
        return self._thread.is_alive()

    @property
    def stopping(self) -> bool:
        """True once :meth:`stop` was called."""
        return self._stop.is_set()

    def _run(self) -> None:
        period, stop, clock, sleep = self.period_ns, self._stop, self._clock_ns, self._sleep_s
        deadline = clock() + period
        try:
            while not stop.is_set():
                now = clock()
                if now < deadline:
                    # time.sleep is clock_nanosleep to an absolute deadline on Linux; at most
                    # one period, so stop() is seen within a period
                    sleep((deadline - now) / 1e9)
                    now = clock()
                late = now - deadline
                if late > self.max_late_ns:
                    self.max_late_ns = late
                if late > period:
                    missed = late // period
                    self.stretches += 1
                    self.stretched_ns += missed * period
                    deadline += missed * period
                self.last_tick_ns = now
                self._tick()
                self.ticks += 1
                deadline += period
        except BaseException as exc:  # noqa: BLE001 - handed to the owner, the thread ends
            self.error = exc
            if self._on_error is not None:
                self._on_error(exc)
