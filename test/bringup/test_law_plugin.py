"""A law from another package: examples/fara_law_boundary_layer, installed into a scratch
directory of its own (``pip install --target``, then on PYTHONPATH: the suite's environment is
not touched), works in every command, over ROS too; a broken plug-in is one line on stderr."""

from __future__ import annotations

import os
from pathlib import Path
import re
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[2]
FARA = Path(sys.executable).with_name('fara')
EXAMPLE = ROOT / 'examples' / 'fara_law_boundary_layer'


def install(package: Path, target: Path) -> dict[str, str]:
    """``package`` installed into ``target``; the environment that sees it."""
    subprocess.run([sys.executable, '-m', 'pip', 'install', '--quiet', '--no-deps',
                    '--no-build-isolation', '--no-index', '--target', str(target),
                    str(package)], check=True, capture_output=True, timeout=300)
    return dict(os.environ, PYTHONPATH=str(target))


def fara(env: dict[str, str], *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([str(FARA), *args], env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope='module')
def env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    return install(EXAMPLE, tmp_path_factory.mktemp('scratch'))


def rmse(text: str) -> list[float]:
    line = next(ln for ln in text.splitlines() if 'RMSE eq 31' in ln)
    return [float(x) for x in re.findall(r'\d\.\d+e[-+]\d+', line)]


@pytest.mark.slow
def test_the_example_law_runs_offline_and_is_in_the_help(env: dict[str, str]) -> None:
    out = fara(env, 'offline', '--controller', 'blsmc', '--duration', '3')
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith('fara offline: blsmc') and out.stderr == ''
    values = rmse(out.stdout)
    assert len(values) == 3 and all(0 < v < 1e-3 for v in values)  # it tracks (SMC: ~1e-4)
    for command in (['offline'], ['run'], ['compare'], ['study', 'tuning']):
        text = ' '.join(fara(env, *command, '--help').stdout.split())
        assert 'blsmc' in text, command
    assert 'blsmc' not in fara(dict(os.environ), 'offline', '--help').stdout  # not installed


@pytest.mark.slow
def test_the_example_law_is_tuned_by_the_study(env: dict[str, str], tmp_path: Path) -> None:
    out = fara(env, 'study', 'tuning', '--laws', 'blsmc', '--conditions', 'ideal', '--budget',
               '2', '--batch', '2', '--seeds', '1', '--holdout', '1', '--holdout-points', '1',
               '--duration', '2.5', '--jobs', '1', '--out', str(tmp_path / 'study'))
    assert out.returncode == 0, out.stderr
    report = (tmp_path / 'study' / 'report.md').read_text()
    assert 'BL-SMC (`blsmc`)' in report  # its label, and its declared gains searched:
    assert all(f'| {gain} |' in report for gain in ('lam', 'k', 'eta', 'phi'))


@pytest.mark.slow
@pytest.mark.ros
def test_the_example_law_runs_over_ros_and_as_a_standby_process(env: dict[str, str],
                                                                 tmp_path: Path) -> None:
    bag = tmp_path / 'blsmc'
    run = fara(env, 'run', '--controller', 'blsmc', '--duration', '2.5', '--bag', str(bag),
               '--isolated')
    assert run.returncode == 0, run.stderr
    analyzed = fara(env, 'analyze', str(bag))
    assert analyzed.returncode == 0, analyzed.stderr
    assert analyzed.stdout.startswith('blsmc: 2501 samples')
    assert all(0 < v < 1e-3 for v in rmse(analyzed.stdout))
    # a plug-in's per-law node runs as fara_controller --law blsmc
    standby = fara(env, 'run', '--controller', 'smc', '--standby', 'blsmc', '--processes',
                   '--duration', '1.5', '--bag', str(tmp_path / 'standby'), '--isolated')
    assert standby.returncode == 0, standby.stderr
    assert 'standby blsmc' in standby.stdout


def test_a_broken_plug_in_is_one_line_and_the_built_in_laws_work(tmp_path: Path) -> None:
    package = tmp_path / 'broken_law'
    (package / 'broken_law').mkdir(parents=True)
    (package / 'broken_law' / '__init__.py').write_text('import no_such_module\n')
    (package / 'setup.py').write_text(
        "from setuptools import setup\nsetup(name='broken_law', version='0.1', "
        "packages=['broken_law'], entry_points={'fara.laws': ['broken = broken_law:LAW']})\n")
    env = install(package, tmp_path / 'scratch')
    out = fara(env, 'offline', '--controller', 'proposed', '--duration', '2.5')
    assert out.returncode == 0, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fara: law 'broken' of package broken_law")
    assert 'no_such_module' in lines[0]
    refused = fara(env, 'offline', '--controller', 'broken', '--duration', '2.5')
    assert refused.returncode == 2 and 'broken' in refused.stderr
