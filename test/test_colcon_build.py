"""A colcon build of src/ gives what ``ros2 run`` needs: lib/<pkg>/<exe> and the ament index."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXECUTABLES = {
    'fara_common': [],
    'fara_sim': ['fara_plant'],
    'fara_observer': ['fara_observer'],
    'fara_controller': ['fara_controller'],
    'fara_recorder': ['fara_recorder'],
    'fara_analysis': ['fara_analyze'],
    'fara_studies': [],
    'fara_bringup': ['fara'],
}


@pytest.fixture(scope='module')
def install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    ws = tmp_path_factory.mktemp('colcon')
    colcon = Path(sys.executable).with_name('colcon')
    proc = subprocess.run(
        [str(colcon), 'build', '--base-paths', str(ROOT / 'src'),
         '--build-base', str(ws / 'build'), '--install-base', str(ws / 'install')],
        cwd=ws, capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f'Summary: {len(EXECUTABLES)} packages finished' in proc.stdout
    return ws / 'install'


@pytest.mark.slow
@pytest.mark.parametrize('pkg', sorted(EXECUTABLES))
def test_executables_and_ament_index(install: Path, pkg: str) -> None:
    prefix = install / pkg
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg).is_file()
    assert (prefix / 'share' / pkg / 'package.xml').is_file()
    for exe in EXECUTABLES[pkg]:
        path = prefix / 'lib' / pkg / exe
        assert path.is_file() and os.access(path, os.X_OK)


@pytest.mark.slow
def test_package_data_and_share_files_are_installed(install: Path) -> None:
    site = next((install / 'fara_common' / 'lib').glob('python3*/site-packages'))
    assert (site / 'fara_common' / 'urdf' / 'fara_at2.urdf').is_file()
    for pkg in ('fara_bringup', 'fara_studies'):  # the launch file's, the offline loop's
        config = install / pkg / 'share' / pkg / 'config'
        assert {'plant.yaml', 'observer.yaml', 'controller.yaml'} <= {
            p.name for p in config.iterdir()}


@pytest.mark.slow
def test_ros2_run_lookup_finds_the_installed_executable(install: Path) -> None:
    # ros2 run resolves <prefix of pkg>/lib/<pkg>/<exe> through the ament index.
    env = dict(os.environ, AMENT_PREFIX_PATH=os.pathsep.join(
        str(install / p) for p in EXECUTABLES))
    code = (
        'from ament_index_python.packages import get_package_prefix as g;'
        'import os;'
        "print(all(os.path.isfile(os.path.join(g(p), 'lib', p, e)) for p, es in "
        f'{EXECUTABLES!r}.items() for e in es))'
    )
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.stdout.strip() == 'True', out.stderr
    # The installed CLI runs from the install space.
    site = os.pathsep.join(str(p) for p in install.glob('*/lib/python3*/site-packages'))
    proc = subprocess.run([str(install / 'fara_bringup' / 'lib' / 'fara_bringup' / 'fara'),
                           '--help'], env=dict(env, PYTHONPATH=site), capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0 and 'offline' in proc.stdout


@pytest.mark.slow
def test_controller_builds_without_the_simulator(tmp_path: Path) -> None:
    """A robot installs the controller and the observer: neither pulls in fara_sim."""
    colcon = Path(sys.executable).with_name('colcon')
    proc = subprocess.run(
        [str(colcon), 'build', '--base-paths', str(ROOT / 'src'),
         '--packages-up-to', 'fara_controller', 'fara_observer',
         '--build-base', str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install')],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    built = {p.name for p in (tmp_path / 'install').iterdir() if p.is_dir()}
    assert built == {'fara_common', 'fara_controller', 'fara_observer'}, built
