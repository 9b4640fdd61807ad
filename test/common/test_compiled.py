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
    listed = set(KERNEL_MODULES)
    assert all(m in listed or m.rpartition('.')[0] in listed for m in _modules_with_kernels())
    assert {m.split('.')[0] for m in KERNEL_MODULES} <= OWN_PACKAGES
    root = Path(__file__).resolve().parents[2] / 'src'
    assert OWN_PACKAGES == {p.parent.name for p in root.glob('*/package.xml')}


def test_a_kernel_outside_the_list_is_refused(tmp_path, monkeypatch) -> None:
    def stray(x: float) -> float:
        return x

    stray.__module__ = 'fara_sim.somewhere_new'
    with pytest.raises(RuntimeError, match='not in fara_common.compiled.KERNEL_MODULES'):
        kernel(stray)
    (tmp_path / 'my_lab_laws.py').write_text(  # a user's module: numba's own check of its file
        'from fara_common.compiled import kernel\n\n\n@kernel\ndef twice(x):\n'
        '    return 2.0 * x\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    import my_lab_laws

    assert my_lab_laws.twice(2.0) == 4.0


def test_the_digest_changes_with_any_kernel_source(monkeypatch, tmp_path) -> None:
    before = compiled._source_digest()
    assert compiled._source_digest() == before  # stable
    real = compiled._module_files

    for name in ('fara_common.model.dynamics', 'fara_controller.laws', 'fara_studies.loop_kernel'):
        files = real(name)
        edited = tmp_path / name / files[-1].name
        edited.parent.mkdir()
        edited.write_bytes(files[-1].read_bytes() + b'\n# one more line\n')
        def swapped(m, name=name, edited=edited, files=files):  # noqa: ANN001, ANN202
            return [*files[:-1], edited] if m == name else real(m)

        monkeypatch.setattr(compiled, '_module_files', swapped)
        assert compiled._source_digest() != before, name
    monkeypatch.setattr(compiled, '_module_files', real)
    assert compiled._source_digest() == before
    assert len(real('fara_controller.laws')) >= 7  # a package: every module of it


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
