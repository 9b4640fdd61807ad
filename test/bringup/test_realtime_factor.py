"""A realtime run that could not keep its deadlines is no realtime run: ``fara run`` fails
below its least real-time factor (0.9 unless ``--min-real-time-factor`` says otherwise),
``fara analyze`` flags such a bag; and ``fara analyze`` of a bag shorter than Table 3's window
says what window it used instead of failing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bag_support import synthetic
from fara_analysis.bag import read_bag
from fara_analysis.integrity import problems
from fara_bringup.bringup import RunError, RunOutcome, RunRequest, run
from fara_bringup.cli import main
from fara_common.contract import LOG_TIME_KEY

SIM_S, WALL_S = 1.5, 10.0
"""A plant beside CPU hogs: 1.5 s simulated in 10 s of wall time (8.5 s given up)."""


def slow_realtime_bag(path: Path) -> Path:
    """Every state of 1.5 s of simulated time, answered, arriving over 10 s of wall time (the
    recorder's log times): nothing lost, no stall longer than 7 ms, only too slow."""
    run = synthetic(SIM_S)
    k = np.arange(run.t.size)
    log_ns = np.round(k * (WALL_S / SIM_S) * 1e6).astype(np.int64)
    return run.write(path, log_time_ns=log_ns, custom_data={LOG_TIME_KEY: 'receive'},
                     plant_status={'mode': 'realtime', 'stretched_s': f'{WALL_S - SIM_S:.3f}'})


def test_analyze_flags_a_realtime_bag_that_gave_up_time(tmp_path: Path, capsys) -> None:
    """It noted the 8.5 s given up and flagged nothing."""
    bag = slow_realtime_bag(tmp_path / 'slow')
    found = problems(read_bag(bag))
    assert found == ['real-time factor 0.15 < 0.9: 1.499 s simulated in '
                     '9.993 s of wall time, 8.500 s of deadlines given up (the plant could not '
                     'keep its deadlines: too busy a machine for a realtime run)'], found
    assert main(['analyze', str(bag), '--window', '0']) == 0
    assert f'FLAGGED {bag}: {found[0]}' in capsys.readouterr().err


def test_a_realtime_bag_that_kept_up_is_not_flagged(tmp_path: Path) -> None:
    run = synthetic(SIM_S)
    bag = run.write(tmp_path / 'ok', custom_data={LOG_TIME_KEY: 'receive'},
                    log_time_ns=np.round(run.t * 1e9 * 1.05).astype(np.int64),  # 0.95
                    plant_status={'mode': 'realtime', 'stretched_s': '0.075'})
    assert problems(read_bag(bag)) == []


def test_a_realtime_run_below_its_least_real_time_factor_fails(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The run (replaced by one that leaves the slow bag) reported success with 15 % of its
    time; its own measure is judged against ``min_real_time_factor``."""
    from fara_bringup.bringup import processes

    def slow(state):
        state.started = True
        slow_realtime_bag(state.req.bag)
        return RunOutcome(state.req.bag, 'realtime', SIM_S, WALL_S, {},
                          plant={'mode': 'realtime', 'stretched_s': '8.500', 'timeouts': '0'})

    monkeypatch.setattr(processes, 'run_processes', slow)
    with pytest.raises(RunError) as err:
        run(RunRequest('proposed', 'realtime', WALL_S, tmp_path / 'bag'), processes=True)
    assert str(err.value).endswith(
        'real-time factor 0.15 < 0.9: 1.500 s simulated in 10.000 s of wall time, 8.500 s of '
        'deadlines given up (the plant could not keep its deadlines: too busy a machine for a '
        'realtime run); a lower --min-real-time-factor accepts it'), err.value
    out = run(RunRequest('proposed', 'realtime', WALL_S, tmp_path / 'accepted',
                         min_real_time_factor=0.1), processes=True)
    assert out.real_time_factor == pytest.approx(0.15)


@pytest.mark.parametrize('value', ['-0.1', '1.5', 'nan', 'x'])
def test_the_least_real_time_factor_is_a_share(tmp_path: Path, capsys, value: str) -> None:
    with pytest.raises(SystemExit) as exc:
        main(['run', '--mode', 'realtime', '--bag', str(tmp_path / 'b'),
              '--min-real-time-factor', value])
    assert exc.value.code == 2
    assert 'argument --min-real-time-factor: expected a number' in capsys.readouterr().err
    with pytest.raises(RunError, match=r'real-time factor must lie in \[0, 1\]'):
        run(RunRequest('proposed', 'realtime', 1.0, tmp_path / 'b',
                       min_real_time_factor=float('nan')))
    assert not (tmp_path / 'b').exists()


def test_analyze_of_a_bag_shorter_than_table_3s_window_says_which_window(
        tmp_path: Path, capsys) -> None:
    """A 1.5 s bag failed on the default window [2 s, end] ("empty window")."""
    bag = synthetic(1.5).write(tmp_path / 'short')
    assert main(['analyze', str(bag)]) == 0
    out, err = capsys.readouterr()
    assert err == ("fara analyze: note: the bag short (1.499 s) ends before the default window "
                   "starts (Table 3's [2 s, end]): RMSE and max |e| are over [0 s, end], the "
                   "start-up transient included (--window chooses another)\n"), err
    assert 'RMSE eq 31 over [0 s, 1.499 s]' in out, out
    # a window given is used as given: one that starts after the bag's end is an error
    assert main(['analyze', str(bag), '--window', '2']) == 2
    assert 'window' in capsys.readouterr().err
