"""The realtime plant's fixed-rate loop: absolute deadlines, stretching instead of catching up,
faults handed to the owner. A simulated clock makes every test exact and speed-independent."""

from __future__ import annotations

from collections.abc import Callable
import sys
import threading

import pytest

from fara_sim.pacing import FixedRateThread, LoopFault, TimerTicks, set_switch_interval

P = 1_000_000  # period, ns


class FakeClock:
    """Monotonic time that only moves when the loop sleeps or a tick "works"."""

    def __init__(self) -> None:
        self.ns = 10 * P

    def __call__(self) -> int:
        return self.ns

    def sleep(self, seconds: float) -> None:
        self.ns += round(seconds * 1e9)


def run_loop(work_ns: Callable[[int], int], ticks: int) -> tuple[FixedRateThread, list[int]]:
    """Run ``ticks`` ticks; tick ``i`` (0-based) takes ``work_ns(i)`` of clock time. Returns the
    loop and the clock time at which each tick started."""
    clock = FakeClock()
    starts: list[int] = []
    loop: FixedRateThread | None = None

    def tick() -> None:
        starts.append(clock.ns)
        clock.ns += work_ns(len(starts) - 1)
        if len(starts) == ticks:
            assert loop is not None
            loop.stop()

    loop = FixedRateThread(P, tick, clock_ns=clock, sleep_s=clock.sleep)
    loop.start()
    loop._thread.join(10.0)  # noqa: SLF001 - the last tick stopped it
    assert not loop.running and loop.error is None
    return loop, starts


def test_ticks_on_absolute_deadlines_without_drift() -> None:
    loop, starts = run_loop(lambda i: 300_000, 50)  # each tick takes 0.3 periods
    first = starts[0]
    assert starts == [first + k * P for k in range(50)]  # sleeping to deadlines, not a period
    assert loop.stretches == 0 and loop.stretched_ns == 0 and loop.max_late_ns == 0
    assert loop.ticks == 50


def test_late_by_less_than_a_period_keeps_the_grid() -> None:
    # tick 3 overruns by 0.6 periods: tick 4 starts late, tick 5 is back on its deadline
    loop, starts = run_loop(lambda i: int(1.6 * P) if i == 3 else 100_000, 8)
    first = starts[0]
    assert starts[4] == first + 3 * P + int(1.6 * P)
    assert starts[5] == first + 5 * P
    assert loop.stretches == 0 and loop.max_late_ns == int(0.6 * P)


def test_falling_behind_gives_up_the_missed_deadlines_instead_of_a_burst() -> None:
    # tick 2 stalls for 7.5 periods (until 9.5 P): the loop neither runs the missed ticks back
    # to back nor loses its grid; it gives up the 7 deadlines 3 P .. 9 P and ticks at 10 P
    stall = int(7.5 * P)
    loop, starts = run_loop(lambda i: stall if i == 2 else 100_000, 10)
    first = starts[0]
    assert starts[3] == first + 10 * P
    gaps = [b - a for a, b in zip(starts[3:], starts[4:])]
    assert gaps == [P] * len(gaps)  # no catch-up burst
    assert loop.stretches == 1 and loop.stretched_ns == 7 * P
    assert loop.max_late_ns == stall - P
    # every period is either ticked or given up: ticks + stretched periods = elapsed periods
    elapsed = (starts[-1] - first) // P + 1
    assert loop.ticks + loop.stretched_ns // P == elapsed


def test_a_loop_that_cannot_keep_up_still_sleeps_between_stretches() -> None:
    # every tick takes 2.3 periods: after each one the missed deadlines are given up and the
    # thread sleeps to the next deadline (never ticks back to back: no core held at priority)
    loop, starts = run_loop(lambda i: int(2.3 * P), 6)
    gaps = {b - a for a, b in zip(starts, starts[1:])}
    assert gaps == {3 * P}
    assert loop.stretches == 5 and loop.stretched_ns == 5 * 2 * P


def test_priority_is_requested_for_the_loop_thread_and_a_refusal_is_reported(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    from fara_sim import pacing

    calls: list[tuple[int, int, int, int]] = []

    def allowed(pid: int, policy: int, param: os.sched_param) -> None:
        calls.append((pid, policy, param.sched_priority, threading.get_native_id()))

    def refused(pid: int, policy: int, param: os.sched_param) -> None:
        raise PermissionError(1, 'Operation not permitted')

    monkeypatch.setattr(pacing.os, 'sched_setscheduler', allowed)
    loop = FixedRateThread(P, lambda: None, priority=0)
    loop.start()
    loop.stop()
    assert loop.priority == 0 and loop.priority_error is None and not calls
    loop = FixedRateThread(P, lambda: None, priority=50)
    loop.start()
    loop.stop()
    assert loop.priority == 50 and loop.priority_error is None
    # pid 0 = the calling thread, and that was the loop thread, not this one
    assert calls[0][:3] == (0, os.SCHED_FIFO, 50)
    assert calls[0][3] != threading.get_native_id()
    monkeypatch.setattr(pacing.os, 'sched_setscheduler', refused)
    loop = FixedRateThread(P, lambda: None, priority=50)
    loop.start()
    loop.stop()
    assert loop.priority == 0 and 'Operation not permitted' in (loop.priority_error or '')


def test_a_raising_tick_ends_the_loop_and_reaches_the_owner() -> None:
    seen: list[BaseException] = []
    done = threading.Event()
    count = [0]

    def tick() -> None:
        count[0] += 1
        if count[0] == 3:
            raise ZeroDivisionError('injected')

    def on_error(exc: BaseException) -> None:
        seen.append(exc)
        done.set()

    clock = FakeClock()
    loop = FixedRateThread(P, tick, on_error=on_error, clock_ns=clock, sleep_s=clock.sleep)
    loop.start()
    assert done.wait(10.0)
    loop._thread.join(10.0)  # noqa: SLF001
    assert not loop.running and isinstance(loop.error, ZeroDivisionError)
    assert seen == [loop.error] and loop.ticks == 2


def test_loop_fault_is_a_system_exit_with_its_message() -> None:
    with pytest.raises(SystemExit) as info:
        raise LoopFault('fara_plant: realtime loop died: boom')
    assert info.value.code == 'fara_plant: realtime loop died: boom'  # exit status 1, message


def test_switch_interval_is_lowered_never_raised() -> None:
    old = sys.getswitchinterval()
    try:
        sys.setswitchinterval(0.005)
        set_switch_interval(2e-4)
        assert sys.getswitchinterval() == pytest.approx(2e-4)
        set_switch_interval(1e-3)
        assert sys.getswitchinterval() == pytest.approx(2e-4)
    finally:
        sys.setswitchinterval(old)


def test_period_must_be_positive() -> None:
    with pytest.raises(ValueError):
        FixedRateThread(0, lambda: None)


# --- TimerTicks: the same counters for the ticks of a timer on the executor ----------------
def timer_ticks(calls_ns: list[int], start_ns: int = 0) -> tuple[TimerTicks, list[int]]:
    """Feed ``calls_ns`` (monotonic times of the timer's calls); returns the counter and the
    times at which the owner's tick ran."""
    ran: list[int] = []
    now = [0]
    ticks = TimerTicks(P, lambda: ran.append(now[0]), start_ns)
    for t in calls_ns:
        now[0] = t
        ticks.tick(t)
    return ticks, ran


def test_timer_calls_on_their_deadlines_are_counted_without_stretches() -> None:
    calls = [k * P + 20_000 for k in range(1, 51)]  # each 20 us after its deadline
    ticks, ran = timer_ticks(calls)
    assert ran == calls and ticks.ticks == 50
    assert ticks.stretches == 0 and ticks.stretched_ns == 0 and ticks.max_late_ns == 20_000
    assert ticks.last_tick_ns == calls[-1]


def test_a_late_timer_call_gives_the_missed_deadlines_up_as_the_thread_does() -> None:
    # deadlines at 1 P, 2 P, ...; the call due at 3 P comes at 10.5 P (the executor was busy):
    # it serves the deadline 10 P, the seven of 3 P .. 9 P are given up, the grid stays
    calls = [1 * P, 2 * P, int(10.5 * P), 11 * P, 12 * P]
    ticks, ran = timer_ticks(calls)
    assert ran == calls
    assert ticks.stretches == 1 and ticks.stretched_ns == 7 * P
    assert ticks.max_late_ns == int(7.5 * P)
    elapsed = calls[-1] // P  # every period ticked or given up
    assert ticks.ticks + ticks.stretched_ns // P == elapsed
    # late by less than a period: no stretch, the next call is on the grid again
    ticks, _ = timer_ticks([1 * P, int(2.9 * P), 3 * P + 1000])
    assert ticks.stretches == 0 and ticks.max_late_ns == int(0.9 * P)


def test_a_raising_timer_tick_ends_the_ticking_and_reaches_the_owner() -> None:
    ran: list[int] = []

    def tick() -> None:
        ran.append(1)
        if len(ran) == 2:
            raise ZeroDivisionError('boom')

    ticks = TimerTicks(P, tick, 0)
    for k in range(1, 6):
        ticks.tick(k * P)  # never raises
    assert len(ran) == 2 and isinstance(ticks.error, ZeroDivisionError)
    assert not ticks.running and ticks.ticks == 1


def test_a_stopped_timer_ticks_no_more() -> None:
    ticks, ran = timer_ticks([P])
    ticks.stop()
    ticks.stop()  # idempotent
    ticks.tick(2 * P)
    assert ran == [P] and ticks.stopping and not ticks.running
    with pytest.raises(ValueError, match='period_ns'):
        TimerTicks(0, lambda: None, 0)
