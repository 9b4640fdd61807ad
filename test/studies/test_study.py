"""``fara study``: outputs and record fields, reproducibility locally and on a Dask cluster,
and the study metrics against hand-checked cases. Short runs (a few simulated seconds)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fara_bringup.cli import main
from fara_common.errors import DomainError
from fara_controller.laws.proposed import ProposedGains
from fara_studies import run as study_run
from fara_studies.metrics import eq14_time_s, eq27_time_s, paper_t_max_s, tol_key
from fara_studies.robustness import draw
from fara_studies.run import RunSpec, check, execute
from fara_studies.runner import run_all
from fara_studies.studies import STUDIES

DURATION = 2.3  # s: just past the 2 s start of the RMSE window


def strip(records: list[dict]) -> list[dict]:
    """Records without the one machine-dependent field."""
    return [{k: v for k, v in r.items() if k != 'wall_time_s'} for r in records]


def test_settling_study_writes_report_results_and_figure(tmp_path: Path) -> None:
    out = tmp_path / 'settling'
    rc = main(['study', 'settling', '--out', str(out), '--duration', str(DURATION),
               '--q0-grid', '0.05,0.2', '--laws', 'proposed,smc', '--jobs', '2'])
    assert rc == 0
    data = json.loads((out / 'results.json').read_text())
    assert data['study'] == 'settling'
    runs = data['runs']
    assert [(r['controller'], r['q0_rad']) for r in runs] == [
        ('proposed', [0.05] * 3), ('smc', [0.05] * 3), ('proposed', [0.2] * 3),
        ('smc', [0.2] * 3)]
    for r in runs:
        assert len(r['rmse_rad']) == 3 and all(v > 0 for v in r['rmse_rad'])
        assert set(r['settling_time_s']) == {'0.001', '0.0001', '1e-05'}
        assert all(len(v) == 3 for v in r['settling_time_s'].values())
    prop = [r for r in runs if r['controller'] == 'proposed']
    g = ProposedGains()
    for r in prop:
        assert r['paper_t_max_s'] == pytest.approx(1 / (0.2 * 0.4) + 1 / (3 * 0.4))
        assert r['eq27_t_max_s'] == pytest.approx(math.pi / (2 * 40 * 10 * 0.4))
        # The proposed law settles to 1e-3 rad no sooner than its own sliding motion allows
        # (eq 14 from e0, less the few ms of the reaching phase) and well within 2 s.
        for tol in ('0.001', '0.0001'):
            for measured, eq14 in zip(r['settling_time_s'][tol], r['eq14_settling_time_s'][tol]):
                assert 0.8 * eq14 < measured < 2.0
        # The guard holds on every step of the RMSE window (the audit's finding).
        assert min(r['guard_active_fraction_window']) > 0.9
    assert prop[1]['settling_time_s']['0.001'][0] > prop[0]['settling_time_s']['0.001'][0]
    report = (out / 'report.md').read_text()
    assert 'fara study settling' in report and '![settling_time](figures/settling_time.png)' \
        in report
    assert (out / 'figures' / 'settling_time.png').stat().st_size > 1000
    assert g.rho1 == 0.6  # the slope statement of the report is about Table 2's rho1


def test_robustness_samples_are_seeded_and_paired() -> None:
    assert draw(3, 7) == draw(3, 7)
    assert draw(3, 7) != draw(3, 8) and draw(3, 7) != draw(4, 7)
    sample = draw(0, 0)
    assert all(-0.3 <= v <= 0.3 for v in sample['mass_error'])
    assert all(0 <= v <= 12 for v in sample['disturbance_amplitude_nm'])


@pytest.fixture(scope='module')
def specs() -> list[RunSpec]:
    plant = draw(11, 0)
    return [RunSpec('t', i, law, DURATION, settings={'law': law}, plant=plant, seed=11)
            for i, law in enumerate(('proposed', 'nftsmc', 'ctc'))] + [
        RunSpec('t', 3, 'proposed', DURATION, plant={'encoder_bits': 18}, noise_rad=1e-6,
                seed=5)]


@pytest.fixture(scope='module')
def serial(specs: list[RunSpec]) -> list[dict]:
    return strip(run_all(specs, jobs=1))


def test_local_processes_give_the_serial_records(specs: list[RunSpec], serial: list[dict]
                                                 ) -> None:
    assert strip(run_all(specs, jobs=2)) == serial
    assert [r['index'] for r in serial] == [0, 1, 2, 3]


def test_dask_local_cluster_gives_the_local_records(specs: list[RunSpec], serial: list[dict]
                                                    ) -> None:
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host='127.0.0.1') as cluster:
        with distributed.Client(cluster) as client:
            got = strip(run_all(specs, scheduler=client))
            assert got == serial
            # ... and through the address, as `fara study --scheduler ADDRESS` does.
            assert strip(run_all(specs[:1], scheduler=cluster.scheduler_address)) == serial[:1]


def test_noise_seed_changes_the_run_and_only_it() -> None:
    base = RunSpec('t', 0, 'proposed', DURATION, plant={'encoder_bits': 18}, noise_rad=1e-5,
                   seed=1)
    a, b = execute(base), execute(base)
    c = execute(RunSpec('t', 0, 'proposed', DURATION, plant={'encoder_bits': 18},
                        noise_rad=1e-5, seed=2))
    assert a['rmse_rad'] == b['rmse_rad'] and a['rmse_rad'] != c['rmse_rad']


def test_eq14_and_eq27_predictions_match_closed_forms() -> None:
    g = ProposedGains()
    # Eq 27 at s0 -> infinity tends to T_max; at s0 = 0 it is 0.
    assert eq27_time_s(1e12, g) == pytest.approx(paper_t_max_s(g)[1], rel=1e-4)
    assert eq27_time_s(0.0, g) == 0.0
    # Eq 14 with psi1 -> 0 is the finite-time e' = -kappa1 e^rho1: closed form
    # (e0^(1-rho1) - tol^(1-rho1)) / (kappa1 (1 - rho1)).
    g0 = ProposedGains(psi1=1e-12)
    e0, tol = 0.3, 1e-4
    exact = (e0 ** 0.4 - tol ** 0.4) / (3.0 * 0.4)
    assert eq14_time_s(e0, tol, g0) == pytest.approx(exact, rel=1e-6)
    assert eq14_time_s(1e-5, 1e-4, g) == 0.0
    assert tol_key(1e-5) == '1e-05'


def test_record_has_no_nan(specs: list[RunSpec], serial: list[dict]) -> None:
    text = json.dumps(serial, allow_nan=False)  # NaN would raise
    assert 'rmse_rad' in text
    assert np.all(np.isfinite([v for r in serial for v in r['rmse_rad']]))


@pytest.mark.slow
@pytest.mark.parametrize(('name', 'extra', 'runs', 'figure'), [
    ('robustness', ['--runs', '1'], 1, 'robustness_distributions'),
    ('delay', ['--max-delay', '1'], 3, 'delay'),
    ('sensing', ['--bits', '16', '--noise', '1e-6', '--velocity-bits', '16'], 4, 'sensing'),
    ('epsilon', ['--epsilons', '2e-4', '--periods', '1e-3'], 2, 'epsilon_period'),
    ('ablation', [], 4, 'ablation_rmse'),
])
def test_every_study_writes_its_outputs(tmp_path: Path, name: str, extra: list[str],
                                        runs: int, figure: str) -> None:
    out = tmp_path / name
    assert main(['study', name, '--out', str(out), '--duration', str(DURATION), '--laws',
                 'proposed', '--jobs', '2', *extra]) == 0
    data = json.loads((out / 'results.json').read_text())
    assert data['study'] == name and len(data['runs']) == runs
    assert all(r['controller'] == 'proposed' and len(r['rmse_rad']) == 3 for r in data['runs'])
    assert all(set(r['settings']) <= set(r) for r in data['runs'])
    assert (out / 'figures' / f'{figure}.png').stat().st_size > 1000
    assert f'figures/{figure}.png' in (out / 'report.md').read_text()


def test_delay_and_velocity_source_change_the_run() -> None:
    base = execute(RunSpec('t', 0, 'proposed', DURATION))
    delayed = execute(RunSpec('t', 0, 'proposed', DURATION, command_delay_steps=1))
    observed = execute(RunSpec('t', 0, 'proposed', DURATION, velocity='observer'))
    assert delayed['rmse_rad'] != base['rmse_rad'] and observed['rmse_rad'] != base['rmse_rad']
    # A one-sample delay on a loop whose guarded velocity gain is K h ~ 1.1 costs accuracy.
    assert worst_of(delayed) > worst_of(base)


def worst_of(record: dict) -> float:
    return max(record['rmse_rad'])


@pytest.mark.parametrize('argv', [
    ['robustness', '--runs', '0'],
    ['robustness', '--runs', '10001'],
    ['robustness', '--seed', '-1'],
    ['sensing', '--seed', '-1'],
    ['delay', '--max-delay', '-1'],
    ['delay', '--max-delay', '1001'],
    ['settling', '--duration', '1e9'],
    ['settling', '--duration', '601'],
    ['settling', '--duration', '0'],
])
def test_bad_options_are_usage_errors_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    out = tmp_path / 'out'
    with pytest.raises(SystemExit) as exc:
        main(['study', argv[0], '--out', str(out), *argv[1:]])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f'fara study {argv[0]}: error: argument {argv[1]}')
    assert 'Traceback' not in '\n'.join(err)
    assert not out.exists()


    # the first: with the default --jobs (a process pool), as the review ran it
@pytest.mark.parametrize(('argv', 'message'), [
    (['settling', '--q0-grid', '100'], 'settling run 0 (proposed): q0_rad must be'),
    (['settling', '--duration', '0.5'], '--duration 0.5 s leaves no sample in the RMSE window'),
    (['settling', '--duration', '2'], '--duration 2 s leaves no sample in the RMSE window'),
    (['epsilon', '--periods', '0.5'], 'dt_s must be'),
    (['sensing', '--bits', '99'], 'encoder_bits must be'),
    (['ablation', '--mass-error', 'nan'], 'mass_error must be finite'),
])
def test_bad_runs_are_one_line_exit_2_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str],
        message: str) -> None:
    out = tmp_path / 'out'
    assert main(['study', argv[0], '--out', str(out), *argv[1:]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('fara study: error: ') and message in err[0]
    assert not out.exists()


def test_out_that_is_a_file_is_refused_before_any_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / 'file'
    out.write_text('x')
    assert main(['study', 'settling', '--out', str(out), '--duration', str(DURATION)]) == 2
    assert 'not a directory' in capsys.readouterr().err
    assert out.read_text() == 'x'


def test_check_needs_a_sample_in_the_rmse_window() -> None:
    """N = round(duration / h) samples at 0, h, ..., (N - 1) h: the window [2 s, end] needs
    (N - 1) h >= 2 s."""
    check(RunSpec('t', 0, 'proposed', 2.001))
    with pytest.raises(DomainError, match='no sample in the RMSE window'):
        check(RunSpec('t', 0, 'proposed', 2.0))
    check(RunSpec('t', 0, 'proposed', 2.1, plant={'dt_s': 0.1}))
    with pytest.raises(DomainError, match='at h = 0.1 s'):
        check(RunSpec('t', 0, 'proposed', 2.04, plant={'dt_s': 0.1}))


def test_a_failing_run_is_recorded_and_the_study_exits_1(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    real = study_run.execute

    def flaky(spec: RunSpec) -> dict:
        if spec.controller == 'smc':
            raise RuntimeError('boom | at step 7')
        return real(spec)

    monkeypatch.setattr(study_run, 'execute', flaky)
    out = tmp_path / 'out'
    rc = main(['study', 'settling', '--out', str(out), '--duration', '2.05', '--q0-grid',
               '0.05', '--laws', 'proposed,smc', '--jobs', '1'])
    assert rc == 1
    err = capsys.readouterr().err.strip().splitlines()  # the progress bar, then one line
    assert '1 of 2 runs failed' in err[-1] and 'run 1, smc: RuntimeError: boom' in err[-1]
    assert not any('Traceback' in line for line in err)
    runs = json.loads((out / 'results.json').read_text())['runs']
    assert [r['controller'] for r in runs] == ['proposed', 'smc']
    assert runs[0]['error'] is None and len(runs[0]['rmse_rad']) == 3
    assert runs[1]['error'] == 'RuntimeError: boom | at step 7' and 'rmse_rad' not in runs[1]
    assert runs[1]['q0_rad'] == [0.05] * 3
    report = (out / 'report.md').read_text()
    assert '2 runs (1 failed)' in report and '**Failed runs** (1 of 2' in report
    assert 'RuntimeError: boom \\| at step 7' in report
    assert (out / 'figures' / 'settling_time.png').exists()


@pytest.mark.parametrize('argv', [['study', '--help'], *[['study', name, '--help']
                                                        for name in STUDIES]])
def test_help_is_plain_text(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """Every study's help (its one-liner appears in `fara study --help`, where argparse
    %-formats it: "20 % mass" once broke it)."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith('usage: fara study') and 'Traceback' not in out
    for study in STUDIES.values():
        if argv == ['study', '--help']:
            assert study.name in out


def test_a_batch_goes_to_the_workers_in_chunks_covering_every_run_once() -> None:
    from fara_studies.runner import CHUNKS_PER_WORKER, MAX_CHUNK, chunks

    for n, workers in ((1, 2), (7, 2), (64, 2), (1000, 2), (5, 8), (300, 3)):
        parts = chunks(n, workers)
        assert [i for p in parts for i in p] == list(range(n))
        assert all(1 <= len(p) <= MAX_CHUNK for p in parts)
        assert len(parts) >= min(n, workers * CHUNKS_PER_WORKER)  # every worker kept busy
