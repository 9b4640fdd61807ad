"""A signal at any moment of ``fara analyze``, ``fara compare`` and ``fara run`` (start-up,
reading and decoding the bags, figures, the final bag check): always exit 128 + the signal
number with one line, never exit 0, never a warning that the interrupt made up (a message
"cannot be decoded", a skipped message), never a traceback. And SIGHUP (a closed terminal)
like SIGTERM."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from test_run_signals import check_bag_closed

from fara_common.cdr import decode_topic
from fara_common.cdr.joint_state import JointStateSerializer
from fara_common.ros.signals import Interrupted
from process_output import FAILURE_SIGNS, Output

FARA = Path(sys.executable).with_name('fara')
SIGNALS = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
IDS = ['SIGINT', 'SIGTERM', 'SIGHUP']


def test_an_interrupt_is_no_error_a_decoder_could_take() -> None:
    """The interrupt raised while a message is decoded ends the decoding (it used to be caught
    as the message's failure: "skipped 3001 of 3001 messages (interrupted by SIGINT)")."""
    assert not issubclass(Interrupted, Exception)
    ser = JointStateSerializer(('joint1', 'joint2', 'joint3'))
    datas = [bytes(ser.serialize(k * 1_000_000, np.zeros(3), np.zeros(3), np.zeros(3)))
             for k in range(5)]

    def reference(_data: bytes, _msgtype: str) -> None:
        raise Interrupted(signal.SIGINT)

    warns: list[str] = []
    with pytest.raises(Interrupted):
        decode_topic('/joint_states', 'sensor_msgs/msg/JointState', datas, warns, reference)
    assert warns == []


def test_an_interrupt_while_diagnostics_are_read_ends_the_read(bag4: Path, monkeypatch) -> None:
    """(It was counted as a /diagnostics message "that cannot be deserialized".)"""
    from fara_analysis import bag as bag_module

    real = bag_module.typestore()

    class Store:
        def deserialize_cdr(self, data: bytes, msgtype: str) -> object:
            if msgtype == 'diagnostic_msgs/msg/DiagnosticArray':
                raise Interrupted(signal.SIGTERM)
            return real.deserialize_cdr(data, msgtype)

    monkeypatch.setattr(bag_module, 'typestore', Store)
    with pytest.raises(Interrupted):
        bag_module.read_bag(bag4)


def test_an_interrupt_that_python_drops_in_a_finalizer_comes_again(capsys) -> None:
    """A signal handled while the garbage collector runs a finalizer raises Interrupted there,
    where Python drops it ("Exception ignored in ..."): it is raised again in the code that
    follows, and nothing is printed (the analysis used to go on and exit 0)."""
    import os

    from fara_common.cli.interrupts import raise_on_signals

    class Finalized:
        def __del__(self) -> None:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler runs here, inside the finalizer
                pass

    with raise_on_signals(), pytest.raises(Interrupted):
        obj = Finalized()
        del obj
        time.sleep(10)  # (what the main code does next; a signal's handler ends the sleep)
    assert 'Exception ignored' not in capsys.readouterr().err


def test_an_interrupt_a_library_took_for_its_own_error_comes_again() -> None:
    """An extension module whose initialisation the interrupt cut short raises ImportError
    from it, which a library's fallback may take: the signal is sent again within
    RESEND_S and the code that follows is interrupted."""
    import os

    from fara_common.cli.interrupts import RESEND_S, raise_on_signals

    start = time.monotonic()
    with raise_on_signals(), pytest.raises(Interrupted):
        try:
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(10)
            except Interrupted as exc:  # as CPython's import of an extension module does
                raise ImportError('initialization failed') from exc
        except ImportError:  # an optional dependency's fallback
            pass
        time.sleep(10)
    assert time.monotonic() - start < RESEND_S + 5.0


def test_an_interrupt_a_library_took_reaches_a_ros_run_started_meanwhile() -> None:
    """The interrupt was taken for an import error while the command started; a ROS run's
    handlers were in place by the time it was sent again, and it was not sent (the run went
    on to exit 0)."""
    import os

    from fara_common.cli.interrupts import RESEND_S, raise_on_signals
    from fara_common.ros.signals import StopRequest

    with raise_on_signals():
        try:
            try:
                os.kill(os.getpid(), signal.SIGHUP)
                time.sleep(10)
            except Interrupted as exc:
                raise ImportError('initialization failed') from exc
        except ImportError:
            pass
        with StopRequest() as stop:  # a ROS run: its loop looks at the request
            end = time.monotonic() + RESEND_S + 5.0
            while not stop.requested and time.monotonic() < end:
                time.sleep(0.01)
        assert stop.signum == signal.SIGHUP


def python_started(pid: int) -> bool:
    """The interpreter of ``pid`` has installed its SIGINT handler (``SigCgt`` in /proc): from
    here on a signal reaches Python code, not the interpreter's start."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('SigCgt:'):
                return bool(int(line.split()[1], 16) >> (signal.SIGINT - 1) & 1)
    except OSError:
        pass
    return False


def seen(err: Output, text: str) -> bool:
    """``text`` is in a line of ``err`` already."""
    return any(text in line for line in list(err.lines))


def signalled(cmd: list[str], sig: int, when: Callable[[Output], bool], delay_s: float,
              timeout_s: float = 180.0) -> tuple[int | None, str, str]:
    """Start ``cmd``, wait until its interpreter is up (:func:`python_started`) and
    ``when(stderr)``, then ``delay_s``, and send ``sig``. Returns (exit status, stdout,
    stderr); exit status None if the command had ended before the signal could be sent (the
    moment is then not tested)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err, out = Output(proc.stderr), Output(proc.stdout)
    sent = False
    try:
        end = time.monotonic() + timeout_s
        while not python_started(proc.pid) and proc.poll() is None and time.monotonic() < end:
            time.sleep(0.001)
        while not when(err) and proc.poll() is None and time.monotonic() < end:
            time.sleep(0.01)
        assert time.monotonic() < end, err.text()
        time.sleep(delay_s)
        if proc.poll() is None:
            proc.send_signal(sig)
            sent = True
        proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return (proc.returncode if sent else None), out.text(), err.text()


def assert_one_line(rc: int, err: str, sig: int, prefix: str) -> None:
    name = signal.Signals(sig).name
    assert rc == 128 + sig, err
    assert not [s for s in FAILURE_SIGNS if s in err], err
    assert 'warning' not in err and 'skipped' not in err and 'cannot be' not in err, err
    assert err.strip().splitlines()[-1].startswith(f'{prefix}: interrupted by {name}'), err


@pytest.fixture(scope='module')
def bag30(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from bag_support import synthetic

    return synthetic(30.0).write(tmp_path_factory.mktemp('bags') / 'proposed')


@pytest.mark.slow
def test_fara_analyze_signalled_at_any_moment(bag30: Path, tmp_path: Path) -> None:
    """A healthy 30 s bag with figures and JSON: its uninterrupted time is measured first,
    then SIGINT, SIGTERM and SIGHUP in turn come at moments from the imports (0.2 s after the
    interpreter is up: it takes some 50 ms here, under load up to 4.5 times that, to reach
    fara's first line; a signal before it meets Python's own handling) through the decoding
    to the figures."""

    def cmd(n: int) -> list[str]:
        return [str(FARA), 'analyze', str(bag30), '--json', str(tmp_path / f'm{n}.json'),
                '--plots', str(tmp_path / f'figs{n}')]

    start = time.monotonic()
    whole = subprocess.run(cmd(0), capture_output=True, text=True, check=False)
    total_s = time.monotonic() - start
    assert whole.returncode == 0 and whole.stderr.count('\n') == 2, whole.stderr  # json, figs
    moments = [0.2, 0.3, 0.45, 0.7, 1.0, 1.3, 1.5, 1.7, 2.0] + [
        f * total_s for f in (0.35, 0.5, 0.65)]
    tested = 0
    for n, delay in enumerate(moments, start=1):
        sig = SIGNALS[n % len(SIGNALS)]
        rc, _, err = signalled(cmd(n), sig, lambda _e: True, delay)
        if rc is None:
            continue
        tested += 1
        assert_one_line(rc, err, sig, 'fara analyze')
        assert err.count('\n') <= 2, err  # one line; before it at most "metrics written"
        assert not list(tmp_path.glob('**/.*partial*')), list(tmp_path.glob('**/.*partial*'))
    assert tested >= len(moments) - 2


def test_fara_analyze_signalled_while_it_imports(bag30: Path, tmp_path: Path) -> None:
    """fara_analyze, the program without ROS, is signalled in its first second (its
    imports: NumPy, Pinocchio, the figures): it printed a KeyboardInterrupt traceback for
    SIGINT and died silently of SIGTERM, because its module imported the analysis before the
    handlers were installed."""
    program = Path(sys.executable).with_name('fara_analyze')
    tested = 0
    for n, delay in enumerate([0.2, 0.3, 0.4, 0.5, 0.65, 0.8]):  # its first line: ~50 ms
        sig = SIGNALS[n % len(SIGNALS)]
        rc, _, err = signalled([str(program), str(bag30), '--json', str(tmp_path / 'm.json')],
                               sig, lambda _e: True, delay)
        if rc is None:
            continue
        tested += 1
        assert_one_line(rc, err, sig, 'fara_analyze')
    assert tested >= 4


@pytest.mark.ros
@pytest.mark.slow
def test_fara_compare_signalled_while_it_analyses(tmp_path: Path) -> None:
    """From the analysis of the bags to the figures, the interrupt is never taken for a bag
    that cannot be decoded, and compare never exits 0 with a result made of it (SIGINT and
    SIGTERM in turn)."""
    moments = [(r'analysing the bags', d) for d in (0.0, 0.1, 0.2, 0.35)] + [
        (r'offline check', 0.05), (r'offline check', 0.5)]
    tested = 0
    for n, (line, delay) in enumerate(moments):
        sig = SIGNALS[n % 2]
        out = tmp_path / f'cmp{n}'
        rc, _, err = signalled(
            [str(FARA), 'compare', '--duration', '2.5', '--out', str(out), '--controllers',
             'smc'], sig, lambda e, line=line: seen(e, line), delay)
        if rc is None:
            continue
        tested += 1
        assert_one_line(rc, err, sig, 'fara compare')
        assert not (out / 'results.json').exists(), err
        assert (out / 'bags' / 'smc' / 'metadata.yaml').is_file(), err  # the finished run
    assert tested >= len(moments) - 1


def run_cmd(bag: Path) -> list[str]:
    return [str(FARA), 'run', '--duration', '2', '--bag', str(bag), '--isolated']


@pytest.mark.ros
@pytest.mark.parametrize('sig', SIGNALS, ids=IDS)
def test_fara_run_signalled_at_start_up(tmp_path: Path, sig: int) -> None:
    """Before any node: the imports, the domain lease, the probe of the domain."""
    for n, delay in enumerate((0.25, 0.6, 1.5)):
        bag = tmp_path / f'bag{n}'
        rc, out, err = signalled(run_cmd(bag), sig, lambda _e: True, delay)
        assert rc is not None, err
        assert_one_line(rc, err, sig, 'fara run')
        assert 'real-time factor' not in out, out


@pytest.mark.ros
@pytest.mark.slow
def test_fara_run_signalled_in_its_final_check(tmp_path: Path) -> None:
    """After the recorder closed the bag (the nodes stopping, the bag check, which take about
    0.35 s from that line to the exit here, longer under load), SIGINT, SIGTERM and SIGHUP in
    turn: the run never reports success, the line says the bag is kept, and it is whole. (A
    signal once the command has printed its result and ended is ignored: the process exits
    with the command's status.)"""
    tested = 0
    for n, delay in enumerate((0.0, 0.03, 0.08, 0.15, 0.0, 0.05)):
        sig = SIGNALS[n % len(SIGNALS)]
        name = signal.Signals(sig).name
        bag = tmp_path / f'bag{n}'
        rc, out, err = signalled(run_cmd(bag), sig, lambda e: seen(e, 'closed /'), delay)
        if rc is None:
            continue
        tested += 1
        assert_one_line(rc, err, sig, 'fara run')
        assert 'real-time factor' not in out, out
        assert err.strip().splitlines()[-1] in (
            f'fara run: interrupted by {name}: stopped; bag {bag} closed',
            f'fara run: interrupted by {name}'), err  # (the second: in the summary's print)
        check_bag_closed(bag)
    assert tested >= 4
