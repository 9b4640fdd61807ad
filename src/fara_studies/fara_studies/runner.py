"""Execute many :class:`RunSpec` runs: local worker processes, or a Dask distributed cluster.

Local (default): ``jobs`` fork workers (:mod:`fara_studies.workers`; ``jobs = 1``: in
this process). With ``scheduler`` (a Dask scheduler address such as ``tcp://host:8786``, or a
:class:`distributed.Client`), the same runs are submitted to that cluster, whose workers must
have this suite installed. Either way a batch goes to the workers in chunks of several runs per
call (:func:`chunks`, :func:`~fara_studies.run.attempt_many`), each run's loop one
compiled call. Either way the records
come back in spec order and, since every run is seeded by its spec, are identical apart from
``wall_time_s``. A run that raises while running becomes a failed record (``attempt``), the
other runs go on; :func:`check_all` checks every spec in this process first (a bad setting or
duration is one :class:`DomainError` before any run starts).

A :class:`Runner` is open for a whole study (one pool or one client for many batches, as the
tuning study's ask-tell loop needs) and owns SIGINT, SIGTERM and SIGHUP meanwhile: a signal only
records a stop request (in the in-process mode it also ends the run in progress); the next
time the runner waits for a run it cancels the queued runs, kills its local workers (a Dask
cluster's futures are cancelled) and raises :class:`~fara_common.ros.signals.Interrupted`, after
every record that finished has been handed to ``on_record``. The caller keeps those and exits
128 + the signal number.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from concurrent.futures.process import BrokenProcessPool
import contextlib
import logging
import os
import signal
import threading
import time
from types import FrameType
from typing import Any
from urllib.parse import urlsplit

from fara_common.errors import DomainError, FaraError
from fara_common.ros.signals import SIGNALS, Interrupted, restore_handlers
from fara_studies.run import RunSpec, attempt, attempt_many, check
from fara_studies.run_config import RunConfig, load_run_config
from fara_studies.workers import start_pool, stop_pool

Record = dict[str, Any]
Progress = Callable[[int], None]
OnRecord = Callable[[int, Record], None]
"""Called in this process with (position in the specs, record) as each run finishes."""

POLL_S = 0.2
"""How often a waiting runner looks for a stop request (s)."""
CHUNKS_PER_WORKER = 4
"""A batch goes to the workers in about this many chunks per worker (several runs per worker
call: a 10 s run's compiled loop takes ~50 ms, its scheduling and pickling a few ms) ..."""
MAX_CHUNK = 8
"""... of at most this many runs (a chunk's records arrive when it ends: an interrupt loses the
unfinished chunks' runs, which stay in the study to be run again)."""


def chunks(n: int, workers: int) -> list[range]:
    """Positions ``0..n-1`` in consecutive chunks for ``workers`` workers (see
    :data:`CHUNKS_PER_WORKER`, :data:`MAX_CHUNK`)."""
    size = max(1, min(MAX_CHUNK, -(-n // (workers * CHUNKS_PER_WORKER))))
    return [range(i, min(n, i + size)) for i in range(0, n, size)]
CONNECT_TIMEOUT_S = 10.0
"""How long to try to reach a Dask scheduler (s)."""
SCHEMES = ('tcp', 'tls')


class WorkerLostError(FaraError):
    """A local worker process died while running (not by a signal to the study)."""


def default_jobs() -> int:
    """The number of cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def check_address(address: str) -> str:
    """``address`` if it is a Dask scheduler address ``tcp://HOST:PORT`` (or ``tls://``),
    else :class:`DomainError` naming the option."""
    text = address.strip()
    if text.startswith('inproc://'):
        raise DomainError(f'--scheduler {address!r}: an inproc:// address names a scheduler '
                          "inside one Python process; give the cluster's tcp://HOST:PORT")
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        port, parts = None, None
    if (parts is None or parts.scheme not in SCHEMES or not parts.hostname or port is None
            or not 0 < port < 65536 or parts.path or parts.query or parts.fragment
            or parts.username is not None or ' ' in text):
        raise DomainError(f'--scheduler {address!r}: expected a Dask scheduler address '
                          'tcp://HOST:PORT (or tls://HOST:PORT)')
    return text


class _InlineStop(BaseException):
    """Raised by the signal handler inside a run executed in this process."""


class Runner:
    """Runs batches of specs on local processes or a Dask cluster (see the module docstring).

    Use as a context manager; :meth:`open` connects to the scheduler (a :class:`DomainError`
    if it cannot) and takes over SIGINT and SIGTERM (main thread only); :meth:`close` gives
    them back and stops the workers.
    """

    def __init__(self, jobs: int | None = None, scheduler: Any = None) -> None:
        self.jobs = jobs or default_jobs()
        self.scheduler = scheduler
        self.signum: int | None = None
        self._old: dict[int, Any] = {}
        self._pool: Any = None
        self._client: Any = None
        self._own_client = False
        self._inline_running = False

    # -- life cycle -------------------------------------------------------------------------

    @property
    def where(self) -> str:
        """Where the runs go, for the report."""
        if self.scheduler is not None:
            name = self.scheduler if isinstance(self.scheduler, str) else 'a Dask client'
            return f'Dask scheduler {name}'
        return f'{self.jobs} local process(es)'

    def open(self) -> Runner:
        if self.scheduler is not None and self._client is None:
            self._connect()
        if threading.current_thread() is threading.main_thread() and not self._old:
            for s in SIGNALS:
                self._old[s] = signal.signal(s, self._handle)
        return self

    def close(self) -> None:
        try:
            if self._pool is not None:
                stop_pool(self._pool)
                self._pool = None
            if self._client is not None and self._own_client:
                self._client.close()
            self._client = None
        finally:
            old, self._old = self._old, {}
            restore_handlers(old, self.signum)

    def __enter__(self) -> Runner:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum
        if self._inline_running:
            raise _InlineStop()

    def check_stop(self) -> None:
        """Raise :class:`Interrupted` if a signal came."""
        if self.signum is not None:
            raise Interrupted(self.signum)

    def _connect(self) -> None:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - distributed is a requirement
            raise DomainError(f'--scheduler needs dask distributed: {exc}') from None
        if isinstance(self.scheduler, Client):
            self._client, self._own_client = self.scheduler, False
            return
        address = check_address(str(self.scheduler))
        quiet = logging.getLogger('distributed')
        level = quiet.level
        quiet.setLevel(logging.CRITICAL)  # its own retry messages; we say it in one line
        try:
            self._client = Client(address, timeout=f'{CONNECT_TIMEOUT_S}s')
        except (OSError, ValueError, TypeError) as exc:
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise DomainError(f'--scheduler {address}: cannot reach the Dask scheduler '
                              f'within {CONNECT_TIMEOUT_S:g} s ({text})') from None
        finally:
            quiet.setLevel(level)
        self._own_client = True

    # -- running ----------------------------------------------------------------------------

    def run(self, specs: Sequence[RunSpec], on_record: OnRecord | None = None
            ) -> list[Record]:
        """Run ``specs``; their records in spec order (``on_record`` as each finishes).
        Raises :class:`Interrupted` on a stop request, :class:`WorkerLostError` if a local worker
        died on its own."""
        self.check_stop()
        if not specs:
            return []
        if self._client is not None:
            return self._run_dask(specs, on_record)
        if self.jobs <= 1:
            return self._run_inline(specs, on_record)
        return self._run_pool(specs, on_record)

    def _run_inline(self, specs: Sequence[RunSpec], on_record: OnRecord | None
                    ) -> list[Record]:
        out = []
        for i, spec in enumerate(specs):
            self.check_stop()
            self._inline_running = True
            try:
                record = attempt(spec)
            except _InlineStop:
                record = None
            finally:
                self._inline_running = False
            self.check_stop()
            assert record is not None
            out.append(record)
            if on_record:
                on_record(i, record)
        return out

    def _run_pool(self, specs: Sequence[RunSpec], on_record: OnRecord | None
                  ) -> list[Record]:
        if self._pool is None:
            self._pool = start_pool(self.jobs)
        parts = chunks(len(specs), self.jobs)
        try:
            futures: dict[Future, range] = {
                self._pool.submit(attempt_many, [specs[i] for i in part]): part
                for part in parts}
        except BrokenProcessPool:
            self._lost(0)
        out: list[Record | None] = [None] * len(specs)
        pending = set(futures)
        try:
            while pending:
                self.check_stop()
                done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: futures[f].start):
                    try:
                        records = fut.result()
                    except BrokenProcessPool:
                        self._lost(sum(r is not None for r in out))
                    for i, record in zip(futures[fut], records):
                        out[i] = record
                        if on_record:
                            on_record(i, record)
            self.check_stop()
        except BaseException:
            stop_pool(self._pool)
            self._pool = None
            raise
        return [r for r in out if r is not None]

    def _lost(self, finished: int) -> None:
        """A worker died: a signal to the whole group (the handler runs within ms), or not."""
        time.sleep(0.1)
        self.check_stop()
        raise WorkerLostError(f'a worker process died during a run (killed by the system?) after '
                         f'{finished} run(s) of this batch finished')

    def _run_dask(self, specs: Sequence[RunSpec], on_record: OnRecord | None
                  ) -> list[Record]:
        from distributed import as_completed as dask_completed

        workers = max(1, len(self._client.scheduler_info().get('workers', {})))
        parts = chunks(len(specs), workers)
        futures = self._client.map(attempt_many, [[specs[i] for i in part] for part in parts],
                                   pure=False)
        index = {f.key: part for f, part in zip(futures, parts)}
        out: list[Record | None] = [None] * len(specs)
        ac = dask_completed(futures)
        try:
            while not ac.is_empty():
                self.check_stop()
                batch = ac.next_batch(block=False) if ac.has_ready() else []
                if not batch:
                    time.sleep(min(POLL_S, 0.05))
                    continue
                for fut in sorted(batch, key=lambda f: index[f.key].start):
                    for i, record in zip(index[fut.key], fut.result()):
                        out[i] = record
                        if on_record:
                            on_record(i, record)
            self.check_stop()
        except BaseException:
            with contextlib.suppress(Exception):
                self._client.cancel(futures)
            raise
        return [r for r in out if r is not None]


def check_all(specs: Sequence[RunSpec]) -> None:
    """:func:`~fara_studies.run.check` every spec (each run configuration loaded once)."""
    configs: dict[tuple[str, str | None], RunConfig] = {}
    for spec in specs:
        key = (spec.controller, spec.config_dir)
        if key not in configs:
            try:
                configs[key] = load_run_config(spec.controller, config_dir=spec.config_dir)
            except (ValueError, TypeError, KeyError) as exc:
                raise DomainError(f'{spec.controller}: {exc}') from None
        check(spec, configs[key])


def run_all(specs: Sequence[RunSpec], jobs: int | None = None, scheduler: Any = None,
            progress: Progress | None = None, checked: bool = False) -> list[Record]:
    """Check every spec (unless ``checked``: the caller has), then run them locally (``jobs``,
    default the core count) or on ``scheduler``; records in spec order, a run that raised as a
    failed record."""
    if not checked:
        check_all(specs)
    done = 0

    def count(_i: int, _record: Record) -> None:
        nonlocal done
        done += 1
        if progress:
            progress(done)

    with Runner(jobs if scheduler is None else None, scheduler) as runner:
        if scheduler is None and len(specs) <= 1:
            runner.jobs = 1
        return runner.run(specs, count)
