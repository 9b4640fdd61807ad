"""What paces the realtime plant: a fixed-rate loop on its own thread, scheduled against
absolute monotonic deadlines (:class:`FixedRateThread`), or the ticks of a timer on the node's
executor, counted the same way (:class:`TimerTicks`).

``deadline_(k+1) = deadline_k + period``: sleeping until each absolute deadline (instead of
sleeping one period after the work) does not accumulate drift, and a tick that starts late by
less than one period is followed by the next one on the original grid.

Falling behind. A tick that would start more than one whole period after its deadline means
that deadlines were missed (the thread was not scheduled, or the last tick took too long). The
loop does not run the missed ticks back to back to catch up: it gives up every deadline that
has passed (``m = floor(lateness / period) + 1`` of them), sleeps to the next deadline of the
grid and ticks there. The owner therefore never sees a burst of ticks; for the plant this means
that its simulated time is *stretched* (one step per tick, never several steps in a row with a
stale torque), and the thread sleeps after every stretch (so at a realtime priority it can
never hold a core). Each such event counts in :attr:`FixedRateThread.stretches` and the periods
given up in :attr:`FixedRateThread.stretched_ns`.

Scheduling. Most of the late ticks on a loaded machine come from the scheduler: a thread that
uses a good part of a core competes with every other runnable thread (the floor of
bench/floor.c, which only sleeps, is favoured by the same scheduler). ``priority > 0`` puts the
loop thread in the ``SCHED_FIFO`` class at that priority, as ros2_control's controller manager
does for its update loop, so it runs as soon as its deadline comes. Without the permission
(CAP_SYS_NICE or an ``RLIMIT_RTPRIO`` limit) the loop stays on the normal scheduler and
:attr:`FixedRateThread.priority_error` says why.

A tick that raises ends the loop: the exception is kept in :attr:`FixedRateThread.error` and
``on_error`` (if given) is called with it from the loop thread; the owner must end loudly.

Python threads share one interpreter lock. A waking loop thread that finds the lock held by
a thread running Python code gets it only after ``sys.getswitchinterval()`` (5 ms by default),
so :func:`set_switch_interval` is applied by the owner of a realtime loop (see
:data:`SWITCH_INTERVAL_S`).

A timer on the executor (:class:`TimerTicks`; rcl's timer keeps absolute call times and skips
the periods that passed, as the thread gives missed deadlines up) runs each step on the thread
that runs the nodes' callbacks: in one process the observer's and controller's answers to a
state run before the next step, and no second thread competes for the interpreter lock. That
is what ``fara run`` uses in one process (bench/realtime_pacing.py measured it against the
thread); a plant on its own keeps the thread (SCHED_FIFO possible, no callback in its way).
No ROS import here.
"""

from __future__ import annotations

from collections.abc import Callable
import os
import sys
import threading
import time

from fara_common.errors import DomainError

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
    * ``last_tick_ns``: monotonic time of the last tick start (ns);
    * ``priority``: the SCHED_FIFO priority in effect (0: the normal scheduler), set once the
      thread runs; ``priority_error``: why the requested one could not be set.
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
        priority: int = 0,
    ) -> None:
        if int(period_ns) <= 0:
            raise DomainError(f'period_ns must be > 0, got {period_ns}')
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
        self.requested_priority = int(priority)
        self.priority = 0
        self.priority_error: str | None = None
        self._started = threading.Event()

    def start(self) -> None:
        """Start ticking (the first tick is one period from now); returns once the thread runs
        at its scheduling class (:attr:`priority`, :attr:`priority_error` are then set)."""
        self._thread.start()
        self._started.wait(5.0)

    def _set_priority(self) -> None:
        if self.requested_priority <= 0:
            return
        try:  # pid 0: the calling thread
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.requested_priority))
        except (OSError, AttributeError) as exc:  # EPERM without the permission; not Linux
            self.priority_error = f'{type(exc).__name__}: {exc}'
        else:
            self.priority = self.requested_priority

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
        self._set_priority()
        self._started.set()
        period, stop, clock, sleep = self.period_ns, self._stop, self._clock_ns, self._sleep_s
        deadline = clock() + period
        try:
            while not stop.is_set():
                now = clock()
                if now - deadline > period:  # deadlines missed: give them up, see above
                    self.max_late_ns = max(self.max_late_ns, now - deadline)
                    missed = (now - deadline) // period + 1
                    self.stretches += 1
                    self.stretched_ns += missed * period
                    deadline += missed * period
                if now < deadline:
                    # time.sleep is clock_nanosleep to an absolute deadline on Linux; at most
                    # one period, so stop() is seen within a period
                    sleep((deadline - now) / 1e9)
                    now = clock()
                late = now - deadline
                if late > self.max_late_ns:
                    self.max_late_ns = late
                self.last_tick_ns = now
                self._tick()
                self.ticks += 1
                deadline += period
        except BaseException as exc:  # noqa: BLE001 - handed to the owner, the thread ends
            self.error = exc
            if self._on_error is not None:
                self._on_error(exc)


class TimerTicks:
    """The counters of :class:`FixedRateThread` for the ticks of a periodic timer driven by
    someone else (the plant node's timer on its executor): :meth:`tick` is called at each
    timer call with the monotonic time (ns).

    The deadlines are ``start_ns + k period``, the timer's own grid (rcl keeps absolute call
    times and skips the periods that passed when it was late). A call more than one period
    after the deadline it was due for serves the latest deadline passed instead: the ones in
    between are given up (one stretch, counted as :class:`FixedRateThread` counts them).
    ``priority`` is always 0 (the executor's thread is not re-scheduled)."""

    def __init__(self, period_ns: int, tick: Callable[[], None], start_ns: int) -> None:
        if int(period_ns) <= 0:
            raise DomainError(f'period_ns must be > 0, got {period_ns}')
        self.period_ns = int(period_ns)
        self._tick = tick
        self._start_ns = int(start_ns)
        self._deadline_ns = self._start_ns + self.period_ns
        self.ticks = self.stretches = self.stretched_ns = self.max_late_ns = 0
        self.last_tick_ns: int | None = None
        self.error: BaseException | None = None
        self.priority = 0
        self.running = True
        self.stopping = False

    def tick(self, now_ns: int) -> None:
        """One timer call at monotonic ``now_ns``: count it, then run the owner's tick
        (nothing once stopped or failed). A tick that raises ends the ticking: the exception
        is kept in :attr:`error` for the owner (as :class:`FixedRateThread` keeps it)."""
        if self.stopping or self.error is not None:
            return
        period, late = self.period_ns, now_ns - self._deadline_ns
        self.max_late_ns = max(self.max_late_ns, late)
        if late > period:  # deadlines missed: serve the latest one, give the others up
            missed = late // period
            self.stretches += 1
            self.stretched_ns += missed * period
            self._deadline_ns += missed * period
        self._deadline_ns += period
        self.last_tick_ns = now_ns
        try:
            self._tick()
        except Exception as exc:  # noqa: BLE001 - handed to the owner, the ticking ends
            self.error, self.running = exc, False
            return
        self.ticks += 1

    def stop(self) -> None:
        """No tick runs after this (idempotent; the owner destroys its timer)."""
        self.stopping, self.running = True, False
