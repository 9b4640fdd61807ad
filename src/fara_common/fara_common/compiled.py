"""The compiler of every step's maths: numba's ``njit`` with an on-disk cache that cannot go stale.

Every equation of a control step (the plant, the observer, the laws, the torque) is a function
decorated with :func:`kernel`. Numba compiles it to machine code on its first call and keeps the
result on disk, so a process after the first loads it instead of compiling again.

Numba checks a cached function only against its own source file. A function that calls a kernel
of another file would keep a stale copy of that callee after the callee's file changed. So the
cache of every kernel here lives in a directory named after a digest of all the kernel files
together (:data:`KERNEL_MODULES`): change any one of them and every kernel compiles afresh.

Where the cache lives:

* ``$NUMBA_CACHE_DIR/fara-<digest>/`` if ``NUMBA_CACHE_DIR`` is set;
* else ``$XDG_CACHE_HOME/fara/numba/<digest>/`` (``~/.cache/fara/numba/<digest>/``).

A colcon install into a read-only prefix therefore works: nothing is written beside the
sources. A cache directory that cannot be created or written falls back to compiling in memory,
as numba does, with its warning.

``fastmath`` stays off: the machine code does the IEEE operations that the source writes, in
its order, so the ROS nodes (one kernel call per message) and the offline loop (every step in
one compiled loop) compute the same bits. ``error_model='numpy'``: a division by zero gives an
infinity or NaN, as in NumPy, instead of raising, so a kernel never raises; every caller checks
what it publishes or applies for finiteness.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
import hashlib
from importlib import util
import os
from pathlib import Path
from typing import Any, TypeVar

import numba
from numba.core import config as numba_config
import numpy as np

F = TypeVar('F', bound=Callable[..., Any])

KERNEL_MODULES: tuple[str, ...] = (
    'fara_common.compiled',
    'fara_common.kernel_math',
    'fara_common.model.dynamics',
    'fara_common.trajectory',
    'fara_sim.plant.step',
    'fara_observer.observer.usosmdo',
    'fara_controller.laws',
    'fara_studies.loop_kernel',
)
"""Every module of this project that defines a kernel, or a package whose every module may (the
laws: one file each); :func:`kernel` refuses any other module of :data:`OWN_PACKAGES`, so a new
kernel file cannot be left out of the cache's digest. Modules of other packages (a user's law)
are cached by numba's own check of their file."""

OWN_PACKAGES = frozenset({'fara_common', 'fara_sim', 'fara_observer', 'fara_controller',
                          'fara_recorder', 'fara_analysis', 'fara_studies', 'fara_bringup'})
"""This project's packages (a user's package may be called ``fara_...`` too; every package
under ``src/``, test_compiled.py checks)."""


def _module_files(name: str) -> list[Path]:
    """The source file of module ``name``, or every module file of package ``name``, without
    importing anything (a kernel module is looked for while its package is being imported);
    [] if not installed."""
    top, *rest = name.split('.')
    spec = util.find_spec(top)  # a top-level name: found, not imported
    if spec is None or not spec.submodule_search_locations:
        return []
    for root in spec.submodule_search_locations:
        path = Path(root, *rest)
        if path.with_suffix('.py').is_file():
            return [path.with_suffix('.py')]
        if (path / '__init__.py').is_file():
            return sorted(path.glob('*.py'))
    return []


def _source_digest() -> str:
    """Digest of the sources of :data:`KERNEL_MODULES` that are installed (the controller's
    package installs on a robot without the simulator's), and of numba's version."""
    h = hashlib.sha256(numba.__version__.encode())
    for name in KERNEL_MODULES:
        for path in _module_files(name):
            h.update(f'{name}/{path.name}'.encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _listed(module: str) -> bool:
    return module in KERNEL_MODULES or module.rpartition('.')[0] in KERNEL_MODULES


@lru_cache(maxsize=1)
def cache_dir() -> Path:
    """Where this installation's kernels are cached (see the module docstring)."""
    digest = _source_digest()
    base = os.environ.get('NUMBA_CACHE_DIR')
    if base:
        return Path(base) / f'fara-{digest}'
    xdg = os.environ.get('XDG_CACHE_HOME') or str(Path.home() / '.cache')
    return Path(xdg) / 'fara' / 'numba' / digest


def kernel(fn: F | None = None, *, signature: Any = None) -> Any:
    """Compile ``fn`` with numba (``njit``, ``cache=True``, ``nogil``, ``error_model='numpy'``,
    no fastmath) into :func:`cache_dir`.

    ``signature``: an explicit numba signature (the function is then compiled, or loaded from
    the cache, at import, and can be passed to another kernel as a first-class function, as
    every law's command is). Usable as ``@kernel`` or ``@kernel(signature=...)``.
    """

    def wrap(f: F) -> F:
        module = f.__module__
        if module.split('.')[0] in OWN_PACKAGES and not _listed(module):
            raise RuntimeError(f'{module} defines a kernel but is not in '
                               'fara_common.compiled.KERNEL_MODULES')
        saved = numba_config.CACHE_DIR
        numba_config.CACHE_DIR = str(cache_dir())
        try:  # numba picks the cache's directory when the dispatcher is made
            options = {'cache': True, 'nogil': True, 'error_model': 'numpy'}
            if signature is None:
                return numba.njit(**options)(f)
            return numba.njit(signature, **options)(f)
        finally:
            numba_config.CACHE_DIR = saved

    return wrap if fn is None else wrap(fn)


def entry_point(dispatcher: Any, *example_args: Any) -> Callable[..., Any]:
    """The compiled version of ``dispatcher`` for the types of ``example_args`` (compiled now,
    or loaded from the cache; nothing runs), to be called without numba's type dispatch.

    The dispatch costs 2-3 us a call for a record argument (numba types a structured array in
    Python), more than the kernel itself on a 3-joint arm; the 1 kHz paths of the nodes call
    the entry point instead. It checks no type: the caller passes arguments of exactly these
    types (its own records, and float64 vectors of the right length: :func:`vector`). Uses
    ``Dispatcher.compile``, which returns the compile result's entry point (a test pins it).
    """
    return dispatcher.compile(tuple(numba.typeof(a) for a in example_args))


def vector(values: Any, n: int) -> Any:
    """``values`` as a new C-contiguous, writable float64 vector of ``n`` values (what every
    kernel's vector argument is compiled for); ValueError otherwise."""
    out = np.array(values, dtype=np.float64)
    if out.shape != (n,):
        raise ValueError(f'expected {n} values, got shape {out.shape}')
    return out
