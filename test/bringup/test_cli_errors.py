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
