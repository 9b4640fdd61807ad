"""SIGINT, SIGTERM and SIGHUP (a closed terminal) at any moment: ``fara run`` stops in order,
closes its bag, leaves no process behind; node processes signalled all at once (as ``ros2
launch`` and systemd do) exit 0 without a traceback."""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

from fara_analysis.bag import read_bag
from fara_bringup.bringup import RunRequest
from fara_bringup.bringup.processes import start_node_process
from fara_bringup.domains import lease_domain
from fara_bringup.registry import NODES
from process_output import FAILURE_SIGNS, Output

FARA = Path(sys.executable).with_name('fara')
def children_of(pid: int) -> list[int]:
    """Live processes whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / 'stat').read_text().rsplit(')', 1)[1].split()
            except OSError:
                continue
            if int(stat[1]) == pid and stat[0] != 'Z':
                out.append(int(entry.name))
    return out


def unexpected_warnings(data) -> list[str]:
    """Warnings of a bag other than states re-published on the plant's command timeout (which
    a loaded machine provokes; the analysis keeps the first of each stamp)."""
    return [w for w in data.warnings if 'repeat an earlier stamp' not in w]


def check_bag_closed(bag: Path) -> None:
    assert (bag / 'metadata.yaml').is_file()
    data = read_bag(bag)
    assert not unexpected_warnings(data)
    stamps = data.joint_states.stamp_ns
    assert stamps[0] == 0 and len(stamps) > 100


@pytest.mark.ros
@pytest.mark.parametrize('processes', [False, pytest.param(True, marks=pytest.mark.slow)],
                         ids=['in-process', 'processes'])
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=['SIGINT', 'SIGTERM', 'SIGHUP'])
def test_fara_run_stops_cleanly_on_a_signal(tmp_path: Path, sig: int, processes: bool) -> None:
    bag = tmp_path / 'bag'
    cmd = [str(FARA), 'run', '--duration', '20', '--bag', str(bag), '--isolated']
    proc = subprocess.Popen(cmd + (['--processes'] if processes else []),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err = Output(proc.stderr)
    try:
        # the loop runs: the progress line has passed 2 s simulated
        assert err.wait_for(r'\b[1-9]\d*\.\d/20 s simulated', 180), err.text()
        children = children_of(proc.pid)
        proc.send_signal(sig)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = err.text()
    assert proc.returncode == 128 + sig, text
    assert not [s for s in FAILURE_SIGNS if s in text], text
    assert f'interrupted by {signal.Signals(sig).name}: stopped; bag {bag} closed' in text
    check_bag_closed(bag)
    if processes:
        assert len(children) == len(NODES)
        assert not [c for c in children if Path(f'/proc/{c}').exists()]  # stopped and reaped


@pytest.mark.ros
@pytest.mark.slow
def test_nodes_die_with_a_killed_fara_run(tmp_path: Path) -> None:
    """SIGKILL leaves no handler to run: the nodes get SIGTERM from the kernel
    (PR_SET_PDEATHSIG), close the bag and exit."""
    bag = tmp_path / 'bag'
    proc = subprocess.Popen([str(FARA), 'run', '--duration', '20', '--bag', str(bag),
                             '--isolated', '--processes'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = Output(proc.stderr)
    try:
        assert err.wait_for(r'\b[1-9]\d*\.\d/20 s simulated', 180), err.text()
        children = children_of(proc.pid)
        assert len(children) == len(NODES)
        proc.kill()
        proc.wait(timeout=10)
        end = time.monotonic() + 30
        while time.monotonic() < end and any(Path(f'/proc/{c}').exists() for c in children):
            time.sleep(0.1)
        assert not [c for c in children if Path(f'/proc/{c}').exists()]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = err.text()
    assert not [s for s in FAILURE_SIGNS if s in text], text
    assert (bag / 'metadata.yaml').is_file()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=['SIGINT', 'SIGTERM', 'SIGHUP'])
def test_all_nodes_signalled_at_once_under_load_exit_0_without_traceback(
        tmp_path: Path, sig: int) -> None:
    """The four executables in realtime (the plant's 1 kHz thread publishing), then the signal
    to every one of them at the same moment, as a launch file's Ctrl-C does. The run's gate
    (which starts the realtime plant's loop) is opened from here."""
    import rclpy
    from rclpy.context import Context

    from fara_bringup.bringup.gate import open_gate
    from fara_common.ros.executor import make_executor

    lease = lease_domain()
    bag = tmp_path / 'bag'
    req = RunRequest('proposed', 'realtime', 10.0, bag, domain_id=lease.domain_id)
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id))
    procs = {}
    context = Context()
    rclpy.init(context=context, domain_id=lease.domain_id)
    gate = None
    try:
        for info in NODES:
            procs[info.stem] = start_node_process(req, info.stem, env, stdout=subprocess.PIPE,
                                                  stderr=subprocess.STDOUT, text=True)
        outputs = {stem: Output(p.stdout) for stem, p in procs.items()}
        seen = [0]
        gate, _ = open_gate(context, lambda _data: seen.__setitem__(0, seen[0] + 1))
        assert outputs['plant'].wait_for('plant running in realtime', 120)
        assert outputs['recorder'].wait_for('recording', 120)
        executor = make_executor(context)
        executor.add_node(gate)
        deadline = time.monotonic() + 60
        while seen[0] < 2000 and time.monotonic() < deadline:  # the loop under way at 1 kHz
            executor.spin_once(timeout_sec=0.1)
        executor.remove_node(gate)
        executor.shutdown()
        assert seen[0] >= 2000, 'the realtime loop did not get under way'
        for p in procs.values():
            os.kill(p.pid, sig)
        for stem, p in procs.items():
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:  # its threads' stacks (SIGUSR1: faulthandler)
                os.kill(p.pid, signal.SIGUSR1)
                time.sleep(1.0)
                p.kill()
                p.wait()
                pytest.fail(f'{stem} did not stop within 30 s of the signal:\n'
                            f'{outputs[stem].text()[-6000:]}')
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        if gate is not None:
            gate.destroy_node()
        context.try_shutdown()
        lease.release()
    for stem, p in procs.items():
        text = outputs[stem].text()
        assert p.returncode == 0, (stem, text)
        assert not [s for s in FAILURE_SIGNS if s in text], (stem, text)
    assert 'closed' in outputs['recorder'].text()
    assert (bag / 'metadata.yaml').is_file()
    data = read_bag(bag)
    assert not unexpected_warnings(data) and len(data.joint_states) > 100


@pytest.mark.ros
@pytest.mark.slow
def test_fara_compare_on_sigterm_exits_143_and_leaves_nothing(tmp_path: Path) -> None:
    out = tmp_path / 'cmp'
    proc = subprocess.Popen([str(FARA), 'compare', '--duration', '20', '--out', str(out),
                             '--controllers', 'smc'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err = Output(proc.stderr)
    try:
        assert err.wait_for(r'\b[1-9]\d*\.\d/20 s simulated', 180), err.text()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = err.text()
    assert proc.returncode == 143, text
    assert not [s for s in FAILURE_SIGNS if s in text], text
    assert text.strip().splitlines()[-1] == ('fara compare: interrupted by SIGTERM: stopped; '
                                             'nothing written')
    assert list(tmp_path.iterdir()) == []  # no OUT, no staging directory
