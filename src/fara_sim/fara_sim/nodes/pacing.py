"""A fixed-rate loop on its own thread, scheduled against absolute monotonic deadlines.

``deadline_(k+1) = deadline_k + period``: sleeping until each absolute deadline (instead of
sleeping one period after the work) does not accumulate drift; a late tick is caught up by
running the next ones without sleeping. Only when the loop falls more than ``max_lag_ns``
behind (overload) does it give up the missed deadlines and restart the schedule from now; the
skipped time is added to :attr:`FixedRateThread.skipped_ns` and counted in ``overruns``.
No ROS import here.
"""

from __future__ import annotations

from collections.abc import Callable
import threading
import time


class FixedRateThread:
    """Calls ``tick()`` every ``period_ns`` (monotonic clock) on a dedicated thread."""

    def __init__(
        self,
        period_ns: int,
        tick: Callable[[], None],
        *,
        name: str = 'fixed_rate',
        max_lag_ns: int | None = None,
    ) -> None:
        self.period_ns = int(period_ns)
        self.max_lag_ns = int(max_lag_ns if max_lag_ns is not None else 100_000_000)
        self._tick = tick
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.ticks = 0
        self.overruns = 0
        self.skipped_ns = 0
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

    def _run(self) -> None:
        period, stop = self.period_ns, self._stop
        deadline = time.monotonic_ns() + period
        try:
            while not stop.is_set():
                delay = deadline - time.monotonic_ns()
                if delay > 0:
                    if stop.wait(delay / 1e9):
                        break
                elif -delay > self.max_lag_ns:
                    self.overruns += 1
                    skipped = (-delay // period) * period
                    self.skipped_ns += skipped
                    deadline += skipped
                self._tick()
                self.ticks += 1
                deadline += period
        except BaseException as exc:  # noqa: BLE001 - reported by the owner, thread ends
            self.error = exc
