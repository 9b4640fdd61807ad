"""The offline closed loop: Table 3 over 30 s, the CLI, and determinism."""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from fara_analysis.metrics import PAPER_TABLE3_RMSE_RAD
from fara_bringup.cli import main
from fara_bringup.commands.offline import summarise
from fara_studies.closed_loop import ClosedLoop
from fara_studies.run_config import load_run_config, with_controller

LAWS = ('smc', 'nftsmc', 'proposed')


@pytest.fixture(scope='module')
def table3() -> dict[str, dict]:
    base = load_run_config()
    out = {}
    for law in LAWS:
        cfg = with_controller(base, law)
        loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
        out[law] = summarise(loop, loop.run(30.0, truth=True), 30.0)
    return out


@pytest.mark.slow
def test_table3_ordering_smc_nftsmc_proposed_on_every_joint(table3: dict[str, dict]) -> None:
    smc, nft, prop = (np.array(table3[k]['rmse_rad']) for k in LAWS)
    assert np.all(smc > nft)
    assert np.all(nft > prop)


@pytest.mark.slow
def test_proposed_beats_the_paper_table3_on_every_joint(table3: dict[str, dict]) -> None:
    assert np.all(np.array(table3['proposed']['rmse_rad']) < PAPER_TABLE3_RMSE_RAD['proposed'])


@pytest.mark.slow
def test_proposed_chatters_at_least_50x_less_than_smc(table3: dict[str, dict]) -> None:
    smc = np.array(table3['smc']['mean_abs_dtau_nm'])
    prop = np.array(table3['proposed']['mean_abs_dtau_nm'])
    assert np.all(prop * 50 < smc)


@pytest.mark.slow
def test_runs_are_clean(table3: dict[str, dict]) -> None:
    for law in LAWS:
        s = table3[law]
        assert s['steps'] == 30000
        assert s['non_finite_steps'] == 0
        limits = np.array(load_run_config().controller.config.torque_limits_nm)
        assert np.all(np.array(s['max_abs_tau_nm']) <= limits)


def test_lockstep_loop_is_deterministic() -> None:
    cfg = load_run_config()
    a = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(0.5)
    b = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(0.5)
    assert np.array_equal(a.q_rad, b.q_rad) and np.array_equal(a.tau_nm, b.tau_nm)


def test_offline_cli_writes_the_documented_json(tmp_path: Path, capsys) -> None:
    out = tmp_path / 'm.json'
    assert main(['offline', '--controller', 'smc', '--duration', '2.5', '--q0', '0.05,0,0',
                 '--json', str(out)]) == 0
    printed = capsys.readouterr().out
    assert 'RMSE eq 31 over [2 s, 2.5 s] (rad)' in printed
    assert "paper's Table 3, over [2 s, 30 s] (rad)" in printed
    data = json.loads(out.read_text())
    for key in ('controller', 'duration_s', 'steps', 'rmse_rad', 'mean_abs_dtau_nm',
                'max_abs_tau_nm', 'observer_rms_error', 'guard_active_fraction',
                'saturated_fraction', 'wall_time_s'):
        assert key in data
    assert data['controller'] == 'smc' and data['steps'] == 2500
    assert data['q0_rad'] == [0.05, 0.0, 0.0]
    assert len(data['rmse_rad']) == 3 and all(v > 0 for v in data['rmse_rad'])


@pytest.mark.parametrize('argv, needle', [
    (['offline', '--duration', '-1'], 'expected a number > 0'),
    (['offline', '--q0', '0.1,0.2'], 'expected three'),
    (['offline', '--controller', 'pid'], 'invalid choice'),
    (['offline', '--duration', '1e9'], 'at most 600 s'),  # used to run with memory growing
    (['offline', '--duration', 'inf'], 'expected a number > 0'),
])
def test_offline_cli_rejects_bad_arguments(argv: list[str], needle: str, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err


def test_offline_cli_reports_domain_errors_in_one_line() -> None:
    exe = Path(sys.executable).with_name('fara')
    proc = subprocess.run([str(exe), 'offline', '--duration', '1.0'], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2
    assert 'Traceback' not in proc.stderr
    assert proc.stderr.strip().count('\n') == 0 and 'RMSE window' in proc.stderr


@pytest.mark.parametrize('duration', ['1e-4', '0.0005', '2'])
def test_offline_refuses_a_run_too_short_for_its_window_before_running(
        duration: str, capsys) -> None:
    assert main(['offline', '--duration', duration]) == 2  # 1e-4 was an IndexError
    out, err = capsys.readouterr()
    assert 'RMSE window start (2 s) and one control step (0.001 s)' in err
    assert out == ''  # nothing was simulated


def test_offline_checks_the_json_path_before_simulating(tmp_path: Path, capsys) -> None:
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    for target in (blocker / 'metrics.json', tmp_path):
        assert main(['offline', '--duration', '2.5', '--json', str(target)]) == 2
        out, err = capsys.readouterr()
        assert out == '' and '--json' in err  # refused before the simulation
    assert sorted(p.name for p in tmp_path.iterdir()) == ['file']


def test_the_offline_loop_refuses_a_non_finite_plant_step_as_the_node_does() -> None:
    """The offline loop steps the plant's core: a step that would leave a non-finite state is
    refused and counted (the state kept), and the ground truth it records is the core's."""
    from fara_sim.plant.uncertainty import Disturbance

    cfg = load_run_config('smc')
    loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
    # omega t overflows to inf from t = 1.8 s on, and sin(inf) is NaN (the declared bounds
    # refuse such an omega; the disturbance is swapped in behind them)
    loop.plant_core.plant.disturbance = Disturbance((4.0, 5.0, 6.0), 1e308)
    loop.plant_core.plant.record[0]['step_count'] = 1800
    record = loop.run(0.01, truth=True)
    # the first step is refused: the state is kept (the node keeps it and waits), the loop
    # cannot go on from it; its rows are the times with no valid state
    assert record.refused_steps == 1 and record.t_s.size == 10
    np.testing.assert_allclose(record.t_s, 1.8 + np.arange(10) * 1e-3, rtol=0, atol=1e-12)
    assert np.isfinite(record.q_rad[0]).all() and np.isnan(record.q_rad[1:]).all()
    assert np.isnan(record.tau_nm[1:]).all()
    assert record.psi_nm is not None and np.isnan(record.psi_nm).all()  # not computable


def test_offline_and_analyze_label_their_rows_alike(tmp_path: Path, capsys) -> None:
    """The same figures, the same window: the same label (they used to read "[2 s, end]" /
    "[2, 5] s" and "after 2 s" / "in the window")."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from bag_support import synthetic

    bag = synthetic(4.001).write(tmp_path / 'proposed')  # states 0..4000: t up to 4 s
    assert main(['analyze', str(bag)]) == 0
    analyzed = capsys.readouterr().out.splitlines()
    assert main(['offline', '--duration', '4']) == 0  # states 0..4000 as well
    offline = capsys.readouterr().out.splitlines()

    def labels(lines: list[str]) -> list[str]:
        return [line[:54].strip() for line in lines if line.startswith('  ') and
                ('(rad)' in line[:54] or '(N m)' in line[:54] or 'fraction' in line[:54])]

    shared = [x for x in labels(analyzed) if not x.startswith('settling')]
    assert shared == labels(offline)
    assert 'RMSE eq 31 over [2 s, 4 s] (rad)' in shared
    assert 'observer RMS error over [1 s, 4 s] (N m)' in shared
