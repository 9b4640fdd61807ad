"""One run, one number: ``fara analyze`` of a lockstep bag and ``fara offline`` of the same
configuration use the same samples (states 0..N) and window, so they print the same figures to
the last digit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fara_bringup.bringup import RunRequest, run
from fara_bringup.cli import main
from fara_bringup.domains import lease_domain

pytestmark = pytest.mark.ros

DURATION_S = 2.5


def test_analyze_of_a_run_equals_offline_to_the_last_digit(tmp_path: Path, capfd) -> None:
    bag = tmp_path / 'proposed'
    lease = lease_domain()
    try:
        run(RunRequest('proposed', 'lockstep', DURATION_S, bag, domain_id=lease.domain_id))
    finally:
        lease.release()
    assert main(['analyze', str(bag), '--json', str(tmp_path / 'analyze.json')]) == 0
    assert main(['offline', '--controller', 'proposed', '--duration', str(DURATION_S),
                 '--json', str(tmp_path / 'offline.json')]) == 0
    capfd.readouterr()
    (ros,) = json.loads((tmp_path / 'analyze.json').read_text())
    off = json.loads((tmp_path / 'offline.json').read_text())
    assert ros['samples'] == off['samples'] == round(DURATION_S * 1000) + 1  # states 0..N
    assert ros['window_s'] == off['rmse_window_s'] == [2.0, DURATION_S]
    assert ros['rmse_rad'] == off['rmse_rad']  # exactly: same samples, same function
    assert ros['max_abs_error_rad'] == off['max_abs_error_rad']
    assert ros['mean_abs_dtau_nm'] == off['mean_abs_dtau_nm']
    assert ros['max_abs_tau_nm'] == off['max_abs_tau_nm']
    assert ros['observer_rms_error'] == off['observer_rms_error']
    assert ros['observer_rms_error_smoothed'] == off['observer_rms_error_smoothed']
    assert ros['integrity_problems'] == []
