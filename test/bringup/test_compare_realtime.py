"""``fara compare --mode realtime``: a realtime Table 3 beside the lockstep one, and the loop
figures (states acted on, latency, stalls, plant falling behind) in the report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fara_bringup.cli import main
from fara_bringup.domains import lease_domain


@pytest.mark.ros
@pytest.mark.slow
def test_realtime_report_puts_table3_beside_lockstep(tmp_path: Path, monkeypatch, capfd) -> None:
    lease = lease_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(lease.domain_id))
    out = tmp_path / 'rt'
    try:
        assert main(['compare', '--mode', 'realtime', '--duration', '5', '--out', str(out),
                     '--controllers', 'proposed']) == 0
    finally:
        lease.release()
    capfd.readouterr()
    results = json.loads((out / 'results.json').read_text())
    (run,) = results['runs']
    loop = run['loop']
    # loose sanity bounds (a shared machine): in one process the plant is paced on the
    # executor, so the chain answers a state before the next step (99.99 % in
    # bench/realtime_pacing.py); 90 % leaves room for a loaded machine
    assert 0.9 < loop['acted_on_fraction'] <= 1.0
    assert 0.0 < loop['latency_ms_p50'] <= loop['latency_ms_p99'] <= loop['latency_ms_max']
    assert loop['largest_stall_ms'] >= 0.9
    assert loop['plant_stretches'] is not None  # the realtime plant reports its counters
    assert results['offline_check']['proposed']['rmse_rad'] is not None
    report = (out / 'report.md').read_text()
    assert '## Table 3 in realtime beside lockstep' in report
    assert '| realtime E1 (rad) | lockstep E1 (rad) | realtime / lockstep |' in report
    assert '## Realtime loop: states acted on, latency, stalls' in report
    row = next(line for line in report.splitlines() if line.startswith('| proposed | ')
               and ' % of ' in line)  # the loop table's row
    assert f"{100 * loop['acted_on_fraction']:.2f} % of {loop['states']}" in row
