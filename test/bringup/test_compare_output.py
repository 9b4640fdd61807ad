"""``fara compare`` and its output directory, without ROS (the runs are stand-ins): it never
removes what it did not create, keeps the bags of the runs that finished when it is stopped,
refuses an --out it cannot replace before any work, follows a symbolic link, and gives its
results the user's umask. SIGINT and SIGTERM are handled through the whole command."""

from __future__ import annotations

import json
import os
from pathlib import Path
import signal
import stat
import subprocess
import sys

import pytest

from fara_bringup.bringup import RunOutcome
from fara_bringup.cli import main
from fara_bringup.commands import compare
from fara_common.ros.signals import Interrupted

FAKE_RUNS = '''
import os, signal, sys, time
from pathlib import Path
from fara_bringup.bringup import RunOutcome
from fara_bringup.commands import compare

def run_suite(req, processes=False, progress=None):
    req.bag.mkdir(parents=True)
    (req.bag / 'metadata.yaml').write_text('fake bag')
    return RunOutcome(req.bag, req.mode, 3.0, 0.1, {})

def read_bag(path):  # the analysis: SIGTERM arrives while it works
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)
    raise AssertionError('not interrupted')

compare.run_suite = run_suite
compare.read_bag = read_bag
from fara_bringup.cli import main
sys.exit(main(sys.argv[1:]))
'''


def fake_runs(monkeypatch, interrupt_at: str | None = None, hook=None) -> list[str]:
    """Stand-in runs: each writes a bag; the run of ``interrupt_at`` is stopped by SIGINT
    (as bringup.run reports it) after ``hook(req)``."""
    started: list[str] = []

    def run_suite(req, processes=False, progress=None):
        started.append(req.controller)
        req.bag.mkdir(parents=True)
        (req.bag / 'metadata.yaml').write_text('fake bag')
        if req.controller == interrupt_at:
            if hook is not None:
                hook(req)
            raise Interrupted(signal.SIGINT)
        return RunOutcome(req.bag, req.mode, 3.0, 0.1, {})

    monkeypatch.setattr(compare, 'run_suite', run_suite)
    return started


def fake_compare(monkeypatch) -> None:
    """A comparison that writes a finished output at once."""
    def _compare(args, laws, cfg, out, final, domain_id, finished):
        (out / 'results.json').write_text(json.dumps({'new': True}))
        (out / 'figures').mkdir()
        finished.extend(laws)

    monkeypatch.setattr(compare, '_compare', _compare)


def test_an_interrupt_leaves_a_file_put_in_a_parent_it_created(tmp_path: Path, capsys,
                                                              monkeypatch) -> None:
    new = tmp_path / 'X' / 'new'
    (tmp_path / 'X').mkdir()

    def someone_writes(req) -> None:
        (new / 'user.txt').write_text('mine')
        (new / 'b').mkdir()  # another run's finished bag
        (new / 'b' / 'metadata.yaml').write_text('a bag')

    fake_runs(monkeypatch, interrupt_at='smc', hook=someone_writes)
    assert main(['compare', '--duration', '3', '--out', str(new / 'a')]) == 130
    assert (new / 'user.txt').read_text() == 'mine'  # was removed with X/new
    assert (new / 'b' / 'metadata.yaml').read_text() == 'a bag'
    assert sorted(p.name for p in new.iterdir()) == ['b', 'user.txt']  # no a, no staging
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == 'fara compare: interrupted by SIGINT: stopped; nothing written'


def test_an_interrupt_removes_the_empty_parents_it_created(tmp_path: Path, monkeypatch) -> None:
    fake_runs(monkeypatch, interrupt_at='smc')
    assert main(['compare', '--duration', '3', '--out', str(tmp_path / 'p' / 'q' / 'a')]) == 130
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_keeps_the_bags_of_the_finished_runs(tmp_path: Path, capsys,
                                                         monkeypatch) -> None:
    out = tmp_path / 'cmp'
    fake_runs(monkeypatch, interrupt_at='proposed')
    assert main(['compare', '--duration', '3', '--out', str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f'fara compare: interrupted by SIGINT: stopped; the bags of smc, nftsmc '
                       f'are in {out}/bags (no report)')
    assert sorted(p.name for p in (out / 'bags').iterdir()) == ['nftsmc', 'smc']
    assert 'No report' in (out / 'INCOMPLETE.txt').read_text()
    assert [p.name for p in tmp_path.iterdir()] == ['cmp']  # no staging directory
    # a later comparison may replace it
    fake_compare(monkeypatch)
    assert main(['compare', '--duration', '3', '--out', str(out), '--force']) == 0
    assert json.loads((out / 'results.json').read_text()) == {'new': True}


def test_an_interrupted_replacement_leaves_the_old_output(tmp_path: Path, capsys,
                                                         monkeypatch) -> None:
    out = tmp_path / 'cmp'
    out.mkdir()
    (out / 'results.json').write_text('{"old": true}')
    fake_runs(monkeypatch, interrupt_at='nftsmc')
    assert main(['compare', '--duration', '3', '--out', str(out), '--force']) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].endswith(f'{out} left as it was')
    assert sorted(p.name for p in out.iterdir()) == ['results.json']
    assert [p.name for p in tmp_path.iterdir()] == ['cmp']


def test_sigterm_while_it_analyses_exits_143_with_one_line(tmp_path: Path) -> None:
    out = tmp_path / 'cmp'
    proc = subprocess.run([sys.executable, '-c', FAKE_RUNS, 'compare', '--duration', '3',
                           '--out', str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 143, (proc.returncode, proc.stderr)  # was killed by the signal
    last = proc.stderr.strip().splitlines()[-1]
    assert last == (f'fara compare: interrupted by SIGTERM: stopped; the bags of smc, nftsmc, '
                    f'proposed are in {out}/bags (no report)')
    assert 'Traceback' not in proc.stderr
    assert [p.name for p in tmp_path.iterdir()] == ['cmp']  # no .cmp.partial-* left


def test_out_dot_with_force_is_refused_before_any_run(tmp_path: Path, capsys,
                                                     monkeypatch) -> None:
    (tmp_path / 'results.json').write_text('{}')  # an earlier output, and the cwd
    monkeypatch.chdir(tmp_path)
    started = fake_runs(monkeypatch)
    for given in ('.', str(tmp_path), '..'):
        assert main(['compare', '--duration', '3', '--out', given, '--force']) == 2
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and 'is the current directory or contains it' in err
    assert started == []
    assert [p.name for p in tmp_path.iterdir()] == ['results.json']


def test_out_that_is_a_link_writes_through_to_its_target(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / 'results-old'
    target.mkdir()
    (target / 'results.json').write_text('{"old": true}')
    link = tmp_path / 'results'
    link.symlink_to(target.name)
    fake_compare(monkeypatch)
    assert main(['compare', '--duration', '3', '--out', str(link), '--force']) == 0
    assert link.is_symlink() and os.readlink(link) == 'results-old'  # the link stays
    assert json.loads((target / 'results.json').read_text()) == {'new': True}
    assert sorted(p.name for p in tmp_path.iterdir()) == ['results', 'results-old']


def test_a_dangling_link_is_refused(tmp_path: Path, capsys, monkeypatch) -> None:
    link = tmp_path / 'results'
    link.symlink_to('gone')
    started = fake_runs(monkeypatch)
    assert main(['compare', '--duration', '3', '--out', str(link), '--force']) == 2
    assert 'symbolic link' in capsys.readouterr().err and started == []


@pytest.mark.parametrize('mask', [0o022, 0o077, 0o002])
def test_results_get_the_users_umask(tmp_path: Path, monkeypatch, mask: int) -> None:
    fake_compare(monkeypatch)
    old = os.umask(mask)
    try:
        assert main(['compare', '--duration', '3', '--out', str(tmp_path / 'cmp')]) == 0
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / 'cmp').stat().st_mode)
    assert mode == 0o777 & ~mask  # mkdtemp's 0700 before


def test_a_failed_run_keeps_the_finished_bags_and_says_so_in_one_line(tmp_path: Path, capsys,
                                                                      monkeypatch) -> None:
    from fara_bringup.bringup import RunError

    def run_suite(req, processes=False, progress=None):
        req.bag.mkdir(parents=True)
        if req.controller == 'nftsmc':
            raise RunError('the loop stalled')
        return RunOutcome(req.bag, req.mode, 3.0, 0.1, {})

    monkeypatch.setattr(compare, 'run_suite', run_suite)
    out = tmp_path / 'cmp'
    assert main(['compare', '--duration', '3', '--out', str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f'fara compare: error: the loop stalled; the bags of smc are in '
                       f'{out}/bags (no report)')
    assert sorted(p.name for p in (out / 'bags').iterdir()) == ['smc']

