"""The one supervision loop of every kind of run (in one process, as processes, launched).

:func:`supervise` spins a :class:`Spinner` until the run is done: the simulated time reaches
the duration (lockstep) or the wall time does (realtime). It raises
:class:`~fara_common.ros.signals.Interrupted` on SIGINT/SIGTERM (recorded by a
:class:`~fara_common.ros.signals.StopRequest`, acted on between two spins), and RunError when a
lockstep loop does not advance for :data:`STALL_S`, a node failed or the plant reports a
foreign command publisher (``Spinner.check``), or another system publishes on the loop's topics
(:class:`~fara_bringup.bringup.graph_watch.ForeignWatch`, once a second).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import time

from fara_bringup.bringup.graph_watch import ForeignWatch
from fara_bringup.bringup.request import RunError, RunRequest
from fara_common.ros.signals import StopRequest

READY_TIMEOUT_S = 60.0
"""How long the nodes may take to find each other before the run is abandoned (wall s)."""
STALL_S = 20.0
"""Lockstep: give up if the simulated time does not advance for this long (wall s); realtime:
if the plant's loop has not started this long after the gate opened."""

Progress = Callable[[float], None]


@dataclass
class Run:
    """One run while it goes: the request, the stop request of its signals, the progress
    callback (simulated s in lockstep, wall s in realtime) and whether its loop has made its
    first step (before that, a failed run leaves nothing behind)."""

    req: RunRequest
    stop: StopRequest
    progress: Progress | None = None
    started: bool = False


class Spinner:
    """What the supervision loop needs from a kind of run."""

    def spin(self) -> None:
        """Handle pending events (returns within ~0.05 s)."""
        raise NotImplementedError

    def sim_ns(self) -> int | None:
        """Simulated time the plant has reached (ns), None before the first state."""
        raise NotImplementedError

    def check(self) -> None:
        """Raise RunError if a node failed or the plant reports foreign commands."""

    def waiting(self) -> str | None:
        """What the plant's step 0 waits for, where known (None otherwise)."""
        return None


def wait_until(spin: Callable[[], None], ready: Callable[[], bool], why: Callable[[], str],
               stop: StopRequest, foreign: ForeignWatch,
               timeout_s: float = READY_TIMEOUT_S) -> None:
    """Spin until ``ready()``; RunError with ``why()`` after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while not ready():
        stop.check()
        foreign.check()
        if time.monotonic() > end:
            raise RunError(f'the nodes did not connect within {timeout_s:g} s: {why()}')
        spin()


def supervise(run: Run, loop: Spinner, foreign: ForeignWatch) -> tuple[float, float]:
    """Spin until the run is done; returns (simulated s, wall s from the first step on: in
    realtime from the plant's first state, so that the gate's opening is not counted as time
    the plant gave up)."""
    req = run.req
    stop_ns = round(req.duration_s * 1e9)
    start = time.monotonic()
    started = False  # lockstep: discovery is not part of the run, time from step 1
    run.started = not req.lockstep  # realtime: the plant may start any moment now
    last_ns: int | None = None
    last_change, last_report = start, 0.0
    while True:
        loop.spin()
        run.stop.check()
        loop.check()
        foreign.check(every_s=1.0)
        now = time.monotonic()
        ns = loop.sim_ns()
        if req.lockstep:
            if ns is not None and ns != last_ns:
                if not started and ns > 0:
                    start, started = now, True
                    run.started = True
                last_ns, last_change = ns, now
            elif now - last_change > STALL_S:
                why = loop.waiting()
                raise RunError(f'lockstep run stalled at t = {(last_ns or 0) / 1e9:.3f} s: no '
                               f'new state for {STALL_S:g} s'
                               + (f' (step 0 waits for {why})' if why else ''))
            shown = (last_ns or 0) / 1e9
            done = last_ns is not None and last_ns >= stop_ns
        else:
            if not started and ns is not None:  # the realtime loop's first state
                start, started = now, True
            elif not started and now - start > STALL_S:
                why = loop.waiting()
                raise RunError(f'the realtime plant did not start within {STALL_S:g} s'
                               + (f' (its loop waits for {why})' if why else ''))
            shown = now - start if started else 0.0
            done = started and shown >= req.duration_s
        if run.progress is not None and (done or now - last_report >= 0.1):
            last_report = now
            run.progress(min(shown, req.duration_s))
        if done:
            wall = time.monotonic() - start
            foreign.settle(loop.spin, run.stop)  # a second system discovered late still fails
            loop.check()
            return (ns or 0) / 1e9, wall
