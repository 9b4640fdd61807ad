"""Local worker processes of a study that never outlive it and never see the terminal's Ctrl-C.

:func:`start_pool` forks ``jobs`` workers of a :class:`ProcessPoolExecutor` at once, from the
calling thread, with SIGINT, SIGTERM and SIGHUP blocked, so no signal reaches a worker before
:func:`_init_worker` has set it up:

- SIGINT ignored: Ctrl-C at a terminal signals the whole process group; the study's main
  process alone decides what happens (a worker's KeyboardInterrupt would print a traceback);
- SIGTERM and SIGHUP at their default action (the fork copied the parent's Python handler,
  which only records a stop request): a worker asked to stop ends at once, it has nothing to
  save;
- ``prctl(PR_SET_PDEATHSIG, SIGKILL)``: the kernel kills the worker when the thread that forked
  it ends, which for the main thread is the study process itself, however it ends (SIGKILL
  included; Linux only, elsewhere a no-op). A worker forked after its parent already died
  exits at once.

:func:`stop_pool` cancels the queued runs and kills the workers (a run in progress is
discarded: its spec is still in the study, so it can be run again).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import ctypes
import multiprocessing
import os
import signal

from fara_common.ros.signals import SIGNALS, blocked_signals

_PR_SET_PDEATHSIG = 1


def _die_with(parent: int) -> None:
    """Ask the kernel for SIGKILL when the parent dies; exit if it died already."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:
        os._exit(1)


def _init_worker(parent: int) -> None:
    """Worker initializer (see the module docstring); runs with the signals blocked."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN if s == signal.SIGINT else signal.SIG_DFL)
    _die_with(parent)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)


def _ready() -> int:
    return os.getpid()


def start_pool(jobs: int) -> ProcessPoolExecutor:
    """A fork pool with its ``jobs`` workers started now (see the module docstring)."""
    ctx = multiprocessing.get_context('fork')
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker,
                               initargs=(os.getpid(),))
    with blocked_signals():
        # With fork, the first submit forks every worker, in this thread (Python >= 3.11).
        first = pool.submit(_ready)
    first.result()
    return pool


def worker_processes(pool: ProcessPoolExecutor) -> list[multiprocessing.process.BaseProcess]:
    """The pool's worker processes (``_processes``: no public accessor exists)."""
    return list((getattr(pool, '_processes', None) or {}).values())


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued runs, kill the workers and wait for them (a few ms)."""
    procs = worker_processes(pool)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.kill()
    for p in procs:
        p.join(timeout=5.0)
    pool.shutdown(wait=True)
