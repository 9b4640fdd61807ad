"""One study run: its specification, and the function that executes it (anywhere).

A :class:`RunSpec` is plain data (picklable, JSON-able settings), so the same run can be
executed in this process, in a local worker process or on a Dask worker; every random input is
drawn from ``seed`` when the spec is made or inside the run, so a run gives the same record
wherever it runs. :func:`execute` returns that record: the run's ``study``, ``index``,
``controller``, ``settings``, ``seed`` and the metrics of :mod:`fara_studies.metrics`;
only ``wall_time_s`` depends on the machine. :func:`check` builds a run without running it, so
a study validates every run in the parent before any is submitted; :func:`attempt` is
:func:`execute` that turns an exception of the run into a failed record (``error``: its text)
instead of ending the study.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
import math
from pathlib import Path
from typing import Any

from fara_common.errors import DomainError, FaraError
from fara_controller.config import controller_setup
from fara_studies.closed_loop import ClosedLoop
from fara_studies.config_files import config_path
from fara_studies.metrics import WINDOW_START_S, run_metrics
from fara_studies.run_config import RunConfig, load_run_config


@dataclass(frozen=True)
class RunSpec:
    """Everything that defines one run."""

    study: str
    index: int
    controller: str
    duration_s: float
    settings: dict[str, Any] = field(default_factory=dict)
    """What the report shows for this run (JSON values); copied to the top level of the record,
    whose ``settings`` lists their names."""
    plant: dict[str, Any] = field(default_factory=dict)
    """Overrides of :class:`PlantConfig` fields (q0_rad, mass_error, dt_s, encoder_bits...)."""
    control: dict[str, Any] = field(default_factory=dict)
    """Overrides of the flat controller parameters (``proposed.epsilon``, ``use_observer``...)."""
    observer_term: bool = False
    """Give the observer term to a law that does not use it (ablation)."""
    noise_rad: float = 0.0
    """Standard deviation of Gaussian position noise before quantisation (rad)."""
    seed: int = 0
    command_delay_steps: int = 0
    estimate_delay_steps: int = 0
    velocity: str = 'measured'
    """``measured``: the controller gets the measured velocity; ``observer``: y2_hat."""
    config_dir: str | None = None


def run_config(controller: str, config_dir: str | None) -> RunConfig:
    """:func:`load_run_config`, parsed once per worker process while the three files hold the
    same bytes (their contents are the cache key; parsing and validating them costs ~12 ms, a
    10 s run ~0.4 s). The returned object is shared by the runs of this process: callers copy
    what they change (:func:`build_loop` does)."""
    files = [Path(config_dir) / f'{n}.yaml' if config_dir is not None else config_path(n)
             for n in ('plant', 'observer', 'controller')]
    contents = tuple(f.read_bytes() if f.is_file() else None for f in files)
    return _run_config(controller, config_dir, contents)


@lru_cache(maxsize=16)
def _run_config(controller: str, config_dir: str | None,
                _contents: tuple[bytes | None, ...]) -> RunConfig:
    return load_run_config(controller, config_dir=config_dir)


def build_loop(spec: RunSpec, cfg: RunConfig | None = None) -> ClosedLoop:
    """The closed loop ``spec`` describes (``cfg``: its already loaded run configuration)."""
    if cfg is None:
        cfg = run_config(spec.controller, spec.config_dir)
    plant = replace(cfg.plant, **spec.plant)
    setup = controller_setup(dict(cfg.raw['controller'], controller=spec.controller,
                                  **spec.control))
    options: dict[str, Any] = {}
    if spec.command_delay_steps or spec.estimate_delay_steps:
        options['command_delay_steps'] = spec.command_delay_steps
        options['estimate_delay_steps'] = spec.estimate_delay_steps
    if spec.velocity != 'measured':
        options['controller_velocity'] = spec.velocity
    if spec.noise_rad:
        options['noise_rad'], options['noise_seed'] = spec.noise_rad, spec.seed
    if spec.observer_term:
        options['observer_term'] = True
    # observer_if_used: an optimisation only, no study metric reads psi_hat
    return ClosedLoop(plant, cfg.observer, setup, observer_if_used=True, **options)


def check(spec: RunSpec, cfg: RunConfig | None = None) -> None:
    """Raise :class:`DomainError` naming the run if ``spec`` cannot run: a setting its loop
    refuses, or a duration that leaves no sample in the metrics window ``[2 s, end]`` (N =
    round(duration / h) steps, the last sample at (N - 1) h)."""
    what = f'{spec.study} run {spec.index} ({spec.controller})'
    try:
        loop = build_loop(spec, cfg)
    except (FaraError, ValueError, TypeError, KeyError) as exc:
        raise DomainError(f'{what}: {exc}') from None
    dt_ns = loop.plant.dt_ns
    n = int(round(spec.duration_s / loop.plant.dt_s))
    last_s = (n - 1) * dt_ns / 1e9
    if n < 1 or last_s < WINDOW_START_S - 1e-12:
        raise DomainError(
            f'--duration {spec.duration_s:g} s leaves no sample in the RMSE window '
            f'[{WINDOW_START_S:g} s, end] at h = {loop.plant.dt_s:g} s ({what}); it must be at '
            f'least {WINDOW_START_S:g} s plus one control step')


def _clean(value: Any) -> Any:
    """JSON-safe: NaN and inf become None, tuples lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def _head(spec: RunSpec) -> dict[str, Any]:
    """The fields of the record that come from the spec alone."""
    return {
        'study': spec.study, 'index': spec.index, 'controller': spec.controller,
        **spec.settings, 'settings': sorted(spec.settings), 'seed': spec.seed,
        'duration_s': spec.duration_s,
        'spec': {k: v for k, v in asdict(spec).items()
                 if k not in ('study', 'index', 'controller', 'settings', 'seed', 'config_dir')},
    }


def execute(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` and return its record (see the module docstring); ``error`` is None."""
    loop = build_loop(spec)
    record = loop.run(spec.duration_s)
    out = _head(spec)
    out['error'] = None
    out.update(run_metrics(record, loop.controller.law, loop.plant.dt_s))
    out['wall_time_s'] = record.wall_time_s
    return _clean(out)


def attempt(spec: RunSpec) -> dict[str, Any]:
    """:func:`execute`, or, if the run raises, the spec's fields with ``error`` = the
    exception's type and text (no metrics, no ``wall_time_s``)."""
    try:
        return execute(spec)
    except Exception as exc:  # noqa: BLE001 - one failed run is a result, not the end
        return _clean({**_head(spec), 'error': f'{type(exc).__name__}: {exc}'})


def attempt_many(specs: list[RunSpec]) -> list[dict[str, Any]]:
    """:func:`attempt` of each spec, in order: one worker call for several runs (the runner's
    chunks), so that a run costs no more scheduling than its loop's compiled call."""
    return [attempt(spec) for spec in specs]
