"""Start-up errors of the node executables and of ``fara run``: one line on stderr naming the
parameter and the rule, exit status 2, no traceback (rclpy raised 15-30 line tracebacks)."""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

from fara_bringup.domains import lease_domain
from fara_studies.config_files import config_dir

BIN = Path(sys.executable).parent


def start(exe: str, *ros_args: str, domain: int) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.run([str(BIN / exe), '--ros-args', *ros_args], capture_output=True,
                          text=True, timeout=120, env=env, stdin=subprocess.DEVNULL)


@pytest.fixture(scope='module')
def domain():
    with lease_domain() as lease:
        yield lease.domain_id


@pytest.fixture(scope='module')
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp('params')
    (d / 'broken.yaml').write_text('/**:\n  ros__parameters:\n    xi1: [3.0\n')
    (d / 'list.yaml').write_text('- 1\n- 2\n')
    return {'broken': d / 'broken.yaml', 'list': d / 'list.yaml', 'missing': d / 'none.yaml'}


CASES = [
    # (executable, ROS arguments, what the line must say)
    ('fara_observer', ['-p', 'xi1:=3'], ['parameter xi1', 'integer', 'double', 'write 3.0']),
    ('fara_observer', ['-p', 'xi1:=.nan'], ['xi1 must be finite, got nan']),
    ('fara_observer', ['-p', 'gamma:=[]'], ['parameter gamma has no value']),
    ('fara_plant', ['-p', 'encoder_bits:=9223372036854775807'],
     ['encoder_bits must be >= 0 and <= 32, got 9223372036854775807']),
    ('fara_controller', ['-p', 'controller:=pid'], ['controller must be one of']),
    ('fara_observer', ['-p', 'xi1'], ['-p xi1', 'NAME:=VALUE']),
    ('fara_recorder', [], ['bag_path is required']),
    ('fara_observer', ['--params-file', '{broken}'], ['{broken}', 'not valid YAML', 'line 4']),
    ('fara_observer', ['--params-file', '{list}'], ['{list}', 'must map node names']),
    ('fara_plant', ['--params-file', '{missing}'], ['{missing}', 'no such file or directory']),
]


@pytest.mark.ros
@pytest.mark.parametrize('exe, args, needles', CASES,
                         ids=[f'{c[0]}:{" ".join(c[1])}' for c in CASES])
def test_a_bad_parameter_ends_the_node_with_one_line_and_status_2(
        exe: str, args: list[str], needles: list[str], domain: int,
        files: dict[str, Path]) -> None:
    args = [a.format(**files) for a in args]
    proc = start(exe, *args, domain=domain)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f'{exe}: error: ')
    for needle in needles:
        assert needle.format(**files) in lines[0]


@pytest.mark.ros
def test_fara_run_names_the_node_and_the_parameter(tmp_path: Path) -> None:
    cfg = tmp_path / 'config'
    shutil.copytree(config_dir(), cfg)
    text = (cfg / 'observer.yaml').read_text()
    (cfg / 'observer.yaml').write_text(text.replace('xi1: 3.0', 'xi1: 3'))
    assert 'xi1: 3\n' in (cfg / 'observer.yaml').read_text()
    proc = subprocess.run([str(BIN / 'fara'), 'run', '--duration', '0.5', '--isolated', '--bag',
                           str(tmp_path / 'out' / 'bag'), '--config-dir', str(cfg)],
                          capture_output=True, text=True, timeout=180)
    assert proc.returncode == 2, proc.stderr
    assert 'Traceback' not in proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith('fara run: error: fara_observer: parameter xi1: 3 is an integer')
    assert not (tmp_path / 'out').exists()  # nothing left behind
