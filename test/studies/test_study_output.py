"""``fara study --out``: results written as the runs finish, an existing output refused unless
--force (which replaces only the study's own outputs, keeping the old ones), and a bad
--scheduler refused in one line before anything is written."""

from __future__ import annotations

import json
from pathlib import Path
import socket

import pytest

from fara_bringup.cli import main
from fara_studies import output as study_output
from fara_studies import run as study_run
from fara_studies import runner as study_runner
from fara_studies.run import RunSpec

DURATION = '2.05'
SETTLING = ['study', 'settling', '--duration', DURATION, '--q0-grid', '0.05', '--laws',
            'proposed,smc', '--jobs', '1']


def tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob('*'))
            if p.is_file()}


def test_results_json_holds_every_finished_run_while_the_study_runs(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Before each run starts, results.json is valid JSON, marked partial, with every run
    finished so far; the last write marks it complete."""
    out = tmp_path / 'out'
    monkeypatch.setattr(study_output, 'PARTIAL_WRITE_INTERVAL_S', 0.0)
    monkeypatch.setattr(study_output, 'WRITE_COST_FACTOR', 0.0)
    real = study_run.execute
    seen: list[tuple[bool, list[int]]] = []

    def spy(spec: RunSpec) -> dict:
        if spec.index > 0:
            data = json.loads((out / 'results.json').read_text())
            seen.append((data['partial'], [r['index'] for r in data['runs']]))
        return real(spec)

    monkeypatch.setattr(study_run, 'execute', spy)
    assert main([*SETTLING[:2], '--out', str(out), *SETTLING[2:], '--q0-grid',
                 '0.05,0.1']) == 0
    assert seen == [(True, [0]), (True, [0, 1]), (True, [0, 1, 2])]
    data = json.loads((out / 'results.json').read_text())
    assert data['partial'] is False and [r['index'] for r in data['runs']] == [0, 1, 2, 3]
    assert not [p for p in out.iterdir() if p.name.startswith('.')]  # no temporary file left


@pytest.mark.parametrize('previous', ['study', 'compare', 'other'])
def test_a_directory_with_files_is_refused_without_force(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], previous: str) -> None:
    out = tmp_path / 'out'
    out.mkdir()
    if previous == 'study':
        assert main([*SETTLING[:2], '--out', str(out), *SETTLING[2:]]) == 0
    elif previous == 'compare':
        (out / 'results.json').write_text('{"runs": {}}\n')
        (out / 'report.md').write_text('# fara compare\n')
    else:
        (out / 'notes.txt').write_text('mine\n')
    before = tree(out)
    capsys.readouterr()
    assert main([*SETTLING[:2], '--out', str(out), *SETTLING[2:]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('fara study: error: --out ')
    assert '--force' in err[0]
    assert tree(out) == before


def test_force_replaces_only_the_study_outputs_and_keeps_the_old_ones(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / 'out'
    out.mkdir()
    # An earlier output with a figure the new study does not make, beside a file of the user's.
    (out / 'results.json').write_text('{"runs": {}}\n')
    (out / 'report.md').write_text('# fara compare\n')
    (out / 'figures').mkdir()
    (out / 'figures' / 'fig4_observer.png').write_bytes(b'old png')
    (out / 'notes.txt').write_text('mine\n')
    old = tree(out)
    assert main([*SETTLING[:2], '--out', str(out), *SETTLING[2:], '--force']) == 0
    assert (out / 'notes.txt').read_text() == 'mine\n'
    assert sorted(p.name for p in (out / 'figures').iterdir()) == ['settling_time.png']
    assert json.loads((out / 'results.json').read_text())['study'] == 'settling'
    kept = [p for p in out.iterdir() if p.name.startswith('replaced-')]
    assert len(kept) == 1
    assert tree(kept[0]) == {k: v for k, v in old.items() if k != 'notes.txt'}
    assert str(kept[0]) in capsys.readouterr().err
    # A second --force keeps both earlier outputs (nothing is ever removed).
    assert main([*SETTLING[:2], '--out', str(out), *SETTLING[2:], '--force']) == 0
    assert len([p for p in out.iterdir() if p.name.startswith('replaced-')]) == 2


def test_an_empty_existing_directory_is_used(tmp_path: Path) -> None:
    out = tmp_path / 'out'
    out.mkdir()
    assert main([*SETTLING[:2], '--out', str(out), *SETTLING[2:]]) == 0
    assert sorted(p.name for p in out.iterdir()) == ['figures', 'report.md', 'results.json']


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(('address', 'message'), [
    ('not a url', 'expected a Dask scheduler address'),
    ('inproc://x', 'inproc://'),
    ('tcp://127.0.0.1', 'expected a Dask scheduler address'),
    ('tcp://127.0.0.1:99999', 'expected a Dask scheduler address'),
    ('tcp://127.0.0.1:{port}', 'cannot reach the Dask scheduler'),
])
def test_a_bad_scheduler_is_one_line_exit_2_and_nothing_written(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
        address: str, message: str) -> None:
    monkeypatch.setattr(study_runner, 'CONNECT_TIMEOUT_S', 2.0)
    out = tmp_path / 'out'
    address = address.format(port=closed_port())
    rc = main(['study', 'settling', '--out', str(out), '--duration', DURATION, '--q0-grid',
               '0.05', '--scheduler', address])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2, err
    assert len(err) == 1 and err[0].startswith('fara study: error: --scheduler ')
    assert message in err[0] and 'Traceback' not in err[0]
    assert not out.exists()
