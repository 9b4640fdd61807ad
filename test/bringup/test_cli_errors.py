"""An error a user can fix is the first and only line a command prints (exit 2), before any
other output. argparse's own usage errors print the usage first (its convention) and exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from fara_bringup.cli import main


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize('argv, needle', [
    (['run', '--bag', '{existing}', '--duration', '1'], 'already exists'),
    (['run', '--bag', '{new}', '--duration', '1', '--standby', 'pid'], 'standby laws'),
    (['run', '--bag', '{new}', '--duration', '1', '--isolated', '--standby', 'proposed'],
     'standby laws'),
    (['compare', '--out', '{existing}', '--duration', '3'], 'exists; pass --force'),
    (['offline', '--duration', '3', '--json', '{existing}'], 'is a directory'),
])
def test_an_error_is_the_only_line(tmp_path: Path, capsys, argv: list[str],
                                   needle: str) -> None:
    existing = tmp_path / 'existing'
    existing.mkdir()
    (existing / 'keep').write_text('x')
    argv = [a.format(existing=existing, new=tmp_path / 'new') for a in argv]
    code, out, err = _run(argv, capsys)
    assert code == 2
    assert out == '' and err.count('\n') == 1, err  # "fara run: ROS domain 0" came first
    assert err.startswith(f'fara {argv[0]}: error: ') and needle in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ['existing']


def test_an_argparse_error_prints_the_usage_then_one_error_line(capsys) -> None:
    code, out, err = _run(['run', '--duration', 'x', '--bag', 'b'], capsys)
    assert code == 2 and out == ''
    lines = err.strip().splitlines()
    assert lines[0].startswith('usage: fara run ')
    assert lines[-1] == "fara run: error: argument --duration: expected a number, got 'x'"


@pytest.mark.parametrize('command', ['{fara} analyze {bag}', '{bin}/fara_control --help'])
def test_output_into_a_closed_pipe_gives_no_traceback(command: str, bag4: Path) -> None:
    """`fara analyze ... | head -c 1`: the reader leaves early; a traceback was printed."""
    import subprocess
    import sys

    exe = Path(sys.executable)
    cmd = command.format(fara=exe.with_name('fara'), bag=bag4, bin=exe.parent)
    proc = subprocess.run(['bash', '-c', f'{cmd} | head -c 1 > /dev/null'], capture_output=True,
                          text=True, timeout=120)
    assert 'Traceback' not in proc.stderr and 'BrokenPipe' not in proc.stderr, proc.stderr


@pytest.mark.parametrize('args, needle', [
    (['--json', '{dir}'], '--json {dir} is a directory; give a file name'),
    (['--markdown', '{dir}'], '--markdown {dir} is a directory; give a file name'),
    (['--json', '{file}/m.json'], '--json {file}/m.json: cannot create it: {file} is not a '
     'directory'),
    (['--plots', '{file}'], '--plots {file} is not a directory'),
    (['--plots', '{file}/figs'], '--plots {file}/figs: cannot create it: {file} is not a '
     'directory'),
    (['--plots', '{new}/figs', '--json', '{dir}'], '--json {dir} is a directory; give a '
     'file name'),
])
def test_analyze_checks_every_output_path_before_reading_a_bag(
        tmp_path: Path, bag4: Path, capsys, args: list[str], needle: str) -> None:
    """It printed the whole report, then "cannot write DIR: Is a directory" without naming
    the option; and nothing is created by the check (no {new}/)."""
    paths = {'dir': tmp_path / 'dir', 'file': tmp_path / 'file', 'new': tmp_path / 'new'}
    paths['dir'].mkdir()
    paths['file'].write_text('x')
    argv = ['analyze', str(bag4), *(a.format(**paths) for a in args)]
    code, out, err = _run(argv, capsys)
    assert code == 2 and out == '', out
    assert err == f'fara analyze: error: {needle.format(**paths)}\n', err
    assert sorted(p.name for p in tmp_path.iterdir()) == ['dir', 'file']
    assert list(paths['dir'].iterdir()) == []


def test_an_output_check_creates_nothing(tmp_path: Path, monkeypatch, capsys) -> None:
    """``fara offline --json /missing/dir/x.json`` made the directories in its check; when the
    run then failed they stayed."""
    from fara_common.errors import DomainError
    from fara_studies.closed_loop import ClosedLoop

    def fail(*_args, **_kwargs):
        raise DomainError('the run failed')

    monkeypatch.setattr(ClosedLoop, 'run', fail)
    target = tmp_path / 'missing' / 'dir' / 'x.json'
    code, out, err = _run(['offline', '--duration', '3', '--json', str(target)], capsys)
    assert code == 2 and err == 'fara offline: error: the run failed\n', err
    assert list(tmp_path.iterdir()) == []
