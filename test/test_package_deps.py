"""Every package.xml declares a rosdep key for what its code imports, and nothing it does not.

After ``rosdep install --from-paths src`` on a ROS machine every import of every node must
resolve: each top-level module imported anywhere in a package (its Python package and its
``launch/`` files, module level or inside functions) is mapped to the rosdep key that provides
it (keys from ros/rosdistro: ``rosdep/base.yaml``, ``rosdep/python.yaml`` and the Jazzy
distribution), and that key must be an ``exec_depend`` or ``depend`` of the package.
Conversely every declared run dependency must be imported by the package (or be listed in
``INDIRECT`` with the reason), so the files cannot rot in either direction.
"""

from __future__ import annotations

import ast
from pathlib import Path
import sys
from xml.etree import ElementTree

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent.name for p in (ROOT / 'src').glob('*/package.xml'))

MODULE_KEYS: dict[str, str] = {
    'rclpy': 'rclpy',
    'builtin_interfaces': 'builtin_interfaces',
    'std_msgs': 'std_msgs',
    'sensor_msgs': 'sensor_msgs',
    'rosgraph_msgs': 'rosgraph_msgs',
    'rcl_interfaces': 'rcl_interfaces',
    'diagnostic_msgs': 'diagnostic_msgs',
    'geometry_msgs': 'geometry_msgs',
    'tf2_msgs': 'tf2_msgs',
    'ament_index_python': 'ament_index_python',
    'launch': 'launch',
    'launch_ros': 'launch_ros',
    'numpy': 'python3-numpy',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'pinocchio': 'pinocchio',
    'numba': 'python3-numba',
    'rosbags': 'python3-rosbags-pip',
    'mcap': 'mcap-ros2-support',  # rosdistro has no key for mcap itself; this pip key pulls it
    'mcap_ros2': 'mcap-ros2-support',
    **{name: name for name in PACKAGES},
}
"""Top-level module -> rosdep key."""

OPTIONAL: dict[str, str] = {
    'dask': 'only with `fara study --scheduler`; no rosdep key exists (pip install distributed)',
    'distributed': 'only with `fara study --scheduler`; no rosdep key exists',
    'optuna': 'only with `fara study tuning`; no rosdep key exists (pip install optuna)',
}
"""Modules without a rosdep key, allowed only inside functions (never at module level)."""

INDIRECT: dict[str, dict[str, str]] = {
    'fara_bringup': {
        'fara_sim': 'fara run and the launch file start its plant node (by the registry\'s name)',
        'fara_observer': 'fara run and the launch file start its observer node (likewise)',
    },
}
"""Declared run dependencies of a package that none of its modules imports, with the reason."""


def _run_depends(pkg: str) -> set[str]:
    root = ElementTree.parse(ROOT / 'src' / pkg / 'package.xml').getroot()
    return {e.text.strip() for tag in ('depend', 'exec_depend') for e in root.iter(tag)
            if e.text}


def _sources(pkg: str) -> list[Path]:
    base = ROOT / 'src' / pkg
    return sorted((base / pkg).rglob('*.py')) + sorted((base / 'launch').glob('*.py'))


def _imports(path: Path) -> dict[str, bool]:
    """Top-level modules imported by ``path`` -> True if any import of it is at module level."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    out: dict[str, bool] = {}
    top_level = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        for name in names:
            mod = name.split('.')[0]
            out[mod] = out.get(mod, False) or id(node) in top_level
    return out


def _third_party(pkg: str) -> dict[str, bool]:
    found: dict[str, bool] = {}
    for path in _sources(pkg):
        for mod, at_top in _imports(path).items():
            if mod in sys.stdlib_module_names or mod == '__future__':
                continue
            found[mod] = found.get(mod, False) or at_top
    return found


def test_every_package_is_checked() -> None:
    assert {'fara_common', 'fara_sim', 'fara_observer', 'fara_controller', 'fara_recorder',
            'fara_analysis', 'fara_studies', 'fara_bringup'} <= set(PACKAGES)


@pytest.mark.parametrize('pkg', PACKAGES)
def test_every_import_has_its_rosdep_key(pkg: str) -> None:
    declared = _run_depends(pkg)
    missing, unknown = [], []
    for mod, at_top in sorted(_third_party(pkg).items()):
        if mod == pkg:
            continue
        if mod in OPTIONAL:
            assert not at_top, f'{pkg}: {mod} must be imported lazily ({OPTIONAL[mod]})'
            continue
        key = MODULE_KEYS.get(mod)
        if key is None:
            unknown.append(mod)
        elif key not in declared:
            missing.append(f'{mod} -> <exec_depend>{key}</exec_depend>')
    assert not unknown, f'{pkg}: imports without a known rosdep key (MODULE_KEYS): {unknown}'
    assert not missing, f'{pkg}/package.xml lacks: {missing}'


@pytest.mark.parametrize('pkg', PACKAGES)
def test_every_declared_dependency_is_used(pkg: str) -> None:
    used = {MODULE_KEYS[m] for m in _third_party(pkg) if m in MODULE_KEYS}
    unused = sorted(_run_depends(pkg) - used - set(INDIRECT.get(pkg, {})))
    assert not unused, f'{pkg}/package.xml declares what no module imports: {unused}'


def test_the_controller_and_observer_do_not_need_the_simulator() -> None:
    for pkg in ('fara_controller', 'fara_observer', 'fara_common'):
        assert 'fara_sim' not in _third_party(pkg), pkg
        assert 'fara_sim' not in _run_depends(pkg), pkg
