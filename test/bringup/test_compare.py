"""``fara compare``: three runs over ROS 2, one report with Table 3, gains, deviations, figures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fara_bringup.cli import main
from fara_bringup.deviations import DEVIATIONS
from fara_bringup.domains import lease_domain

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.ros
@pytest.mark.slow
def test_compare_writes_report_results_and_figures(tmp_path: Path, monkeypatch, capfd) -> None:
    lease = lease_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(lease.domain_id))
    out = tmp_path / 'cmp'
    assert main(['compare', '--duration', '2.5', '--out', str(out),
                 '--controllers', 'smc,proposed']) == 0
    printed = capfd.readouterr().out  # capfd: the EventsExecutor enables faulthandler on fd 2
    assert '\n| smc | ' in printed and '\n| proposed | ' in printed  # one label column
    results = json.loads((out / 'results.json').read_text())
    runs = {r['controller']: r for r in results['runs']}
    assert set(runs) == {'smc', 'proposed'}
    for law, r in runs.items():
        assert (out / 'bags' / law / 'metadata.yaml').is_file()
        assert r['samples'] == 2501
        # lockstep over ROS gives the offline trajectory to the last bit
        assert results['offline_check'][law]['max_abs_dq_vs_bag_rad'] <= 1e-9
    assert all(a > b for a, b in zip(runs['smc']['rmse_rad'], runs['proposed']['rmse_rad']))
    report = (out / 'report.md').read_text()
    for needle in ('## Table 3', 'ours / paper', '## Gains', '`proposed.kappa2`',
                   '## Deviations', 'kappa1^(-1/rho1)', '![fig10_control_torques]'):
        assert needle in report
    for line in report.splitlines():
        if line.startswith('!['):
            target = out / line[line.index('(') + 1:-1]
            assert target.is_file() and target.stat().st_size > 20_000


def test_compare_refuses_to_overwrite(tmp_path: Path, capsys) -> None:
    (tmp_path / 'x').write_text('keep me')
    assert main(['compare', '--duration', '3', '--out', str(tmp_path)]) == 2
    assert 'exists' in capsys.readouterr().err
    assert (tmp_path / 'x').read_text() == 'keep me'
    assert main(['compare', '--duration', '3', '--out', str(tmp_path), '--force']) == 2
    assert 'not a fara compare output' in capsys.readouterr().err
    assert main(['compare', '--duration', '3', '--out', str(tmp_path / 'n'),
                 '--controllers', 'pid']) == 2
    assert 'unknown controller' in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ['x']


def status(argv: list[str]) -> int:
    """Exit status of ``fara ARGV`` (argparse's usage errors exit 2 through SystemExit)."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


@pytest.mark.parametrize('argv, message', [
    (['--duration', '1'], 'RMSE window start (2 s)'),        # used to run all three laws first
    (['--duration', '2'], 'RMSE window start (2 s)'),
    (['--duration', '1e10'], 'at most 600 s'),               # used to end in a traceback
    (['--duration', 'nan'], 'expected a number > 0'),
])
def test_compare_refuses_a_duration_before_any_run(tmp_path: Path, capsys, argv, message) -> None:
    out = tmp_path / 'deep' / 'cmp'
    assert status(['compare', '--out', str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and 'Traceback' not in err
    assert list(tmp_path.iterdir()) == []  # not even the parent folder


def test_compare_out_that_is_a_file_is_refused_before_any_run(tmp_path: Path, capsys) -> None:
    target = tmp_path / 'results'
    target.write_text('a file')
    assert status(['compare', '--duration', '3', '--out', str(target), '--force']) == 2
    assert 'is a file, not a directory' in capsys.readouterr().err  # was NotADirectoryError
    assert target.read_text() == 'a file'


def test_the_paper_page_states_every_deviation() -> None:
    page = (ROOT / 'docs' / 'paper.md').read_text().replace('\\|', '|')
    missing = [d.implemented for d in DEVIATIONS if d.implemented not in page]
    assert not missing, f'docs/paper.md lacks: {missing}'
