"""Execute many :class:`RunSpec` runs: local worker processes, or a Dask distributed cluster.

Local (default): a :class:`concurrent.futures.ProcessPoolExecutor` with ``jobs`` workers
(``jobs = 1``: in this process). With ``scheduler`` (a Dask scheduler address such as
``tcp://host:8786``, or a :class:`distributed.Client`), the same :func:`execute` calls are
submitted to that cluster, whose workers must have this suite installed. Either way the records
come back in spec order and, since every run is seeded by its spec, are identical apart from
``wall_time_s``. :func:`run_all` first checks every spec in this process
(:func:`~fara_bringup.study.run.check`: a bad setting or duration is one :class:`DomainError`
before any run starts); a run that raises while running becomes a failed record
(:func:`~fara_bringup.study.run.attempt`), the other runs go on.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
import multiprocessing
import os
from typing import Any

from fara_bringup.runs import RunConfig, load_run_config
from fara_bringup.study.run import RunSpec, attempt, check
from fara_common.errors import DomainError

Progress = Callable[[int], None]


def default_jobs() -> int:
    """The number of cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def run_local(specs: Sequence[RunSpec], jobs: int, progress: Progress | None = None
              ) -> list[dict[str, Any]]:
    """Run ``specs`` on ``jobs`` local processes; records in spec order."""
    out: list[dict[str, Any] | None] = [None] * len(specs)
    if jobs <= 1 or len(specs) <= 1:
        for i, spec in enumerate(specs):
            out[i] = attempt(spec)
            if progress:
                progress(i + 1)
        return [r for r in out if r is not None]
    ctx = multiprocessing.get_context('fork')
    with ProcessPoolExecutor(max_workers=min(jobs, len(specs)), mp_context=ctx) as pool:
        futures = {pool.submit(attempt, spec): i for i, spec in enumerate(specs)}
        for done, fut in enumerate(as_completed(futures), start=1):
            out[futures[fut]] = fut.result()
            if progress:
                progress(done)
    return [r for r in out if r is not None]


def run_dask(specs: Sequence[RunSpec], scheduler: Any, progress: Progress | None = None
             ) -> list[dict[str, Any]]:
    """Run ``specs`` on the Dask cluster at ``scheduler`` (an address or a Client)."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError as exc:  # pragma: no cover - distributed is a requirement
        raise DomainError(f'--scheduler needs dask distributed: {exc}') from None
    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler, timeout='10s') if own else scheduler
    except OSError as exc:
        raise DomainError(f'cannot reach the Dask scheduler {scheduler}: {exc}') from None
    try:
        futures = client.map(attempt, list(specs), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[dict[str, Any] | None] = [None] * len(specs)
        for done, fut in enumerate(dask_completed(futures), start=1):
            out[index[fut.key]] = fut.result()
            if progress:
                progress(done)
        return [r for r in out if r is not None]
    finally:
        if own:
            client.close()


def check_all(specs: Sequence[RunSpec]) -> None:
    """:func:`~fara_bringup.study.run.check` every spec (each run configuration loaded once)."""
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
            progress: Progress | None = None, checked: bool = False) -> list[dict[str, Any]]:
    """Check every spec (unless ``checked``: the caller has), then run them locally (``jobs``,
    default the core count) or on ``scheduler``; records in spec order, a run that raised as a
    failed record."""
    if not checked:
        check_all(specs)
    if scheduler is not None:
        return run_dask(specs, scheduler, progress)
    return run_local(specs, jobs or default_jobs(), progress)
