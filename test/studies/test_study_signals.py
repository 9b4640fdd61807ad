"""``fara study`` under SIGINT, SIGTERM and SIGKILL: it stops within seconds, leaves no worker
process behind, prints one line and keeps the finished runs in a partial results.json.

Each case starts ``fara study robustness`` as its own process group (many short runs on two
worker processes), waits until some runs have finished, signals the main process or the whole
group and watches what is left. Worker processes are found by their parent pid in /proc."""

from __future__ import annotations

from collections.abc import Iterator
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

FARA = Path(sys.executable).with_name('fara')
STOP_WITHIN_S = 5.0
"""The study must have exited this long after the signal (a run here lasts ~0.15 s)."""


def children(pid: int) -> list[int]:
    """Live processes whose parent is ``pid`` (zombies excluded)."""
    out = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(')') + 2:].split()
        if int(fields[1]) == pid and fields[0] != 'Z':
            out.append(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return False
    return stat[stat.rindex(')') + 2:].split()[0] != 'Z'


def finished_runs(stderr_path: Path) -> int:
    """Runs done according to the last progress line (one line per 10 % on a pipe)."""
    done = 0
    for line in stderr_path.read_text(errors='replace').splitlines():
        if line.endswith(' runs') and '/' in line:
            done = int(line.rsplit(' ', 2)[-2].split('/')[0])
    return done


@pytest.fixture
def study(tmp_path: Path) -> Iterator[tuple[subprocess.Popen, Path, Path, list[int]]]:
    """A long robustness study on two workers, started in its own session, with some runs
    done; yields (process, out dir, stderr file, worker pids). Whatever is left is killed."""
    out = tmp_path / 'out'
    err = tmp_path / 'stderr'
    with err.open('w') as stream:
        proc = subprocess.Popen(
            [str(FARA), 'study', 'robustness', '--runs', '300', '--duration', '2.3', '--laws',
             'proposed,smc', '--jobs', '2', '--out', str(out)],
            stdout=subprocess.DEVNULL, stderr=stream, start_new_session=True)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and finished_runs(err) < 60:
            assert proc.poll() is None, err.read_text()
            time.sleep(0.1)
        assert finished_runs(err) >= 60, err.read_text()
        workers = children(proc.pid)
        assert len(workers) == 2, workers
        yield proc, out, err, workers
    finally:
        for pid in [proc.pid, *workers]:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        proc.wait()


def wait_gone(pids: list[int], within_s: float) -> list[int]:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.05)
    return [p for p in pids if alive(p)]


@pytest.mark.parametrize(('signum', 'group'), [
    (signal.SIGINT, False), (signal.SIGTERM, False), (signal.SIGINT, True),
    (signal.SIGTERM, True)])
def test_a_signal_stops_the_study_and_keeps_the_finished_runs(
        study: tuple[subprocess.Popen, Path, Path, list[int]], signum: int,
        group: bool) -> None:
    proc, out, err, workers = study
    if group:
        os.killpg(proc.pid, signum)
    else:
        os.kill(proc.pid, signum)
    try:
        rc = proc.wait(timeout=STOP_WITHIN_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f'still running {STOP_WITHIN_S} s after {signal.Signals(signum).name}')
    assert rc == 128 + signum
    assert wait_gone(workers, 2.0) == []
    lines = err.read_text().strip().splitlines()
    assert 'Traceback' not in err.read_text()
    name = signal.Signals(signum).name
    assert lines[-1].startswith(f'fara study robustness: interrupted by {name}')
    assert not any('interrupted' in line for line in lines[:-1])
    data = json.loads((out / 'results.json').read_text())
    assert data['partial'] is True and data['study'] == 'robustness'
    runs = data['runs']
    assert 60 <= len(runs) < 600
    assert all(r['error'] is None and len(r['rmse_rad']) == 3 for r in runs)
    assert [r['index'] for r in runs] == sorted({r['index'] for r in runs})
    assert f'{len(runs)} of 600 runs' in lines[-1]
    assert not (out / 'report.md').exists()
    assert sorted(p.name for p in out.iterdir()) == ['results.json']  # no temporary file


def _runs_on_disk(out: Path) -> int:
    try:
        return int(json.loads((out / 'results.json').read_text())['runs_finished'])
    except (OSError, ValueError, KeyError):
        return 0


def test_workers_do_not_outlive_a_killed_study(
        study: tuple[subprocess.Popen, Path, Path, list[int]]) -> None:
    proc, out, _err, workers = study
    deadline = time.monotonic() + 10  # partial writes are at least 2 s apart
    while time.monotonic() < deadline and _runs_on_disk(out) < 1:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=5)
    assert wait_gone(workers, 3.0) == []
    data = json.loads((out / 'results.json').read_text())  # written as the runs finished
    assert data['partial'] is True and len(data['runs']) >= 1


def start(argv: list[str], tmp_path: Path) -> tuple[subprocess.Popen, Path, Path]:
    out, err = tmp_path / 'out', tmp_path / 'stderr'
    with err.open('w') as stream:
        proc = subprocess.Popen([str(FARA), 'study', *argv, '--out', str(out)],
                                stdout=subprocess.DEVNULL, stderr=stream,
                                start_new_session=True)
    return proc, out, err


def test_a_signal_ends_a_run_in_progress_in_one_process(tmp_path: Path) -> None:
    """--jobs 1 runs in the study's own process: SIGINT ends the run it is in (~6 s long)."""
    proc, out, err = start(['settling', '--duration', '120', '--q0-grid', '0.05,0.1', '--laws',
                            'proposed', '--jobs', '1'], tmp_path)
    try:
        deadline = time.monotonic() + 30
        while not (out / 'results.json').exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)  # into the first run
        os.kill(proc.pid, signal.SIGINT)
        rc = proc.wait(timeout=2.0)
    finally:
        if alive(proc.pid):
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert rc == 130, err.read_text()
    text = err.read_text()
    assert 'Traceback' not in text
    assert text.strip().splitlines()[-1].startswith(
        'fara study settling: interrupted by SIGINT; 0 of 2 runs finished')
    data = json.loads((out / 'results.json').read_text())
    assert data['partial'] is True and data['runs'] == []


def test_a_signal_cancels_the_runs_on_a_dask_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host='127.0.0.1') as cluster, \
            distributed.Client(cluster) as client:
        proc, out, err = start(['robustness', '--runs', '300', '--duration', '2.3', '--laws',
                                'proposed,smc', '--scheduler', cluster.scheduler_address],
                               tmp_path)
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and finished_runs(err) < 60:
                assert proc.poll() is None, err.read_text()
                time.sleep(0.1)
            os.kill(proc.pid, signal.SIGTERM)
            rc = proc.wait(timeout=STOP_WITHIN_S)
        finally:
            if alive(proc.pid):
                os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
        assert rc == 143, err.read_text()
        assert 'Traceback' not in err.read_text()
        data = json.loads((out / 'results.json').read_text())
        assert data['partial'] is True and 60 <= len(data['runs']) < 600
        # The cluster is left idle: the queued runs were cancelled, not left to run.
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(client.processing().values()):
            time.sleep(0.1)
        assert not any(client.processing().values())


def test_a_worker_killed_alone_ends_the_study_in_one_line_and_keeps_the_runs(
        study: tuple[subprocess.Popen, Path, Path, list[int]]) -> None:
    proc, out, err, workers = study
    os.kill(workers[0], signal.SIGKILL)
    rc = proc.wait(timeout=STOP_WITHIN_S)
    assert rc == 1
    assert wait_gone(workers, 2.0) == []
    text = err.read_text()
    assert 'Traceback' not in text
    assert text.strip().splitlines()[-1].startswith(
        'fara study robustness: error: a worker process died during a run')
    data = json.loads((out / 'results.json').read_text())
    assert data['partial'] is True and len(data['runs']) >= 60


def test_the_tuning_study_stops_on_a_signal_and_keeps_its_evaluations(tmp_path: Path) -> None:
    proc, out, err = start(['tuning', '--budget', '200', '--laws', 'proposed', '--conditions',
                            'ideal', '--duration', '2.3', '--jobs', '2'], tmp_path)
    try:
        deadline = time.monotonic() + 60
        done = 0
        while time.monotonic() < deadline and done < 20:
            assert proc.poll() is None, err.read_text()
            time.sleep(0.2)
            try:
                done = json.loads((out / 'results.json').read_text())['runs_finished']
            except (OSError, ValueError, KeyError):
                done = 0
        workers = children(proc.pid)
        os.kill(proc.pid, signal.SIGINT)
        rc = proc.wait(timeout=STOP_WITHIN_S)
    finally:
        if alive(proc.pid):
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert rc == 130, err.read_text()
    assert wait_gone(workers, 2.0) == []
    assert 'Traceback' not in err.read_text()
    data = json.loads((out / 'results.json').read_text())
    assert data['partial'] is True and len(data['runs']) >= 20
    assert all(r['role'] in ('reference', 'search') for r in data['runs'])
