"""The compiler's cache can neither go stale nor land beside the sources; the numba internals the
kernels rely on are still there."""

from __future__ import annotations

import ast
from pathlib import Path

import numba
import numpy as np
import pytest

from fara_common import compiled
from fara_common.compiled import KERNEL_MODULES, OWN_PACKAGES, entry_point, kernel, vector

ROOT = Path(__file__).resolve().parents[2]


def _modules_with_kernels() -> set[str]:
    """Every module under src/ that decorates a function with ``kernel``."""
    found = set()
    for path in (ROOT / 'src').glob('*/*/**/*.py'):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and any(
                    (isinstance(d, ast.Name) and d.id == 'kernel')
                    or (isinstance(d, ast.Call) and getattr(d.func, 'id', '') == 'kernel')
                    for d in node.decorator_list):
                rel = path.relative_to(ROOT / 'src').parts[1:]
                found.add('.'.join(rel)[:-3].removesuffix('.__init__'))
                break
    return found


def test_every_module_that_defines_a_kernel_is_in_the_digest() -> None:
    assert _modules_with_kernels() <= set(KERNEL_MODULES)
    assert {m.split('.')[0] for m in KERNEL_MODULES} <= OWN_PACKAGES


def test_a_kernel_outside_the_list_is_refused() -> None:
    def stray(x: float) -> float:
        return x

    stray.__module__ = 'fara_sim.somewhere_new'
    with pytest.raises(RuntimeError, match='not in fara_common.compiled.KERNEL_MODULES'):
        kernel(stray)
    stray.__module__ = 'my_lab_laws.supertwisting'  # a user's package: numba's own check
    assert kernel(stray)(2.0) == 2.0


def test_the_digest_changes_with_any_kernel_source(monkeypatch, tmp_path) -> None:
    before = compiled._source_digest()
    assert compiled._source_digest() == before  # stable
    real = compiled._module_file

    for name in ('fara_common.model.dynamics', 'fara_controller.laws.smc',
                 'fara_bringup.loop_kernel'):
        edited = tmp_path / (name + '.py')
        edited.write_bytes(real(name).read_bytes() + b'\n# one more line\n')
        monkeypatch.setattr(compiled, '_module_file',
                            lambda m, name=name, edited=edited: edited if m == name else real(m))
        assert compiled._source_digest() != before, name
    monkeypatch.setattr(compiled, '_module_file', real)
    assert compiled._source_digest() == before


def test_the_cache_lives_under_numba_cache_dir_or_the_user_cache(monkeypatch, tmp_path) -> None:
    digest = compiled._source_digest()
    monkeypatch.setenv('NUMBA_CACHE_DIR', str(tmp_path / 'n'))
    compiled.cache_dir.cache_clear()
    try:
        assert compiled.cache_dir() == tmp_path / 'n' / f'fara-{digest}'
        monkeypatch.delenv('NUMBA_CACHE_DIR')
        monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path / 'x'))
        compiled.cache_dir.cache_clear()
        assert compiled.cache_dir() == tmp_path / 'x' / 'fara' / 'numba' / digest
    finally:
        compiled.cache_dir.cache_clear()
    assert not any((ROOT / 'src').rglob('*.nbi'))  # nothing beside the sources


def test_entry_point_is_the_compiled_function_without_dispatch() -> None:
    @kernel
    def scaled(a, k: float):  # noqa: ANN001, ANN202
        for i in range(a.shape[0]):
            a[i] *= k
        return a.shape[0]

    scaled.__module__ = 'a_user_package'
    x = np.ones(3)
    direct = entry_point(scaled, x, 1.0)
    assert x.tolist() == [1.0, 1.0, 1.0]  # binding ran nothing
    assert direct(x, 2.5) == 3 and x.tolist() == [2.5, 2.5, 2.5]
    assert isinstance(scaled, numba.core.registry.CPUDispatcher)


def test_vector_copies_into_a_writable_float64_array_of_the_given_length() -> None:
    ro = np.frombuffer(np.ones(3).tobytes())  # read-only, as decoded message bytes are
    out = vector(ro, 3)
    assert out.flags.writeable and out.flags.c_contiguous and out.dtype == np.float64
    assert out is not ro
    assert vector([1, 2, 3], 3).tolist() == [1.0, 2.0, 3.0]
    for bad in ([1.0, 2.0], [[1.0, 2.0, 3.0]], 5.0):
        with pytest.raises(ValueError, match='expected 3 values'):
            vector(bad, 3)
