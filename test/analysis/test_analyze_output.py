"""``fara analyze`` on a full disk: one line, exit 2, and no truncated or empty file (every
file is written to a temporary file and renamed once whole). The disk is a 64 kB tmpfs
(needs root, as on this project's machines and CI; skipped elsewhere)."""

from __future__ import annotations

from collections.abc import Iterator
import os
from pathlib import Path
import subprocess

import pytest

from fara_bringup.cli import main
from fara_common.cli.files import write_text_atomically


@pytest.fixture
def tiny_disk(tmp_path: Path) -> Iterator[Path]:
    disk = tmp_path / 'disk'
    disk.mkdir()
    proc = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=64k', 'tmpfs', str(disk)],
                          capture_output=True, text=True, check=False)
    if proc.returncode:
        pytest.skip(f'cannot mount a tmpfs here: {proc.stderr.strip()}')
    try:
        yield disk
    finally:
        subprocess.run(['umount', str(disk)], check=True)


def _fill(disk: Path, leave: int) -> None:
    """Fill the disk up to ``leave`` bytes."""
    st = os.statvfs(disk)
    free = st.f_bavail * st.f_frsize
    (disk / 'filler').write_bytes(b'\0' * max(free - leave, 0))


def _complete_png(path: Path) -> bool:
    data = path.read_bytes()
    return data.startswith(b'\x89PNG\r\n\x1a\n') and data.endswith(b'IEND\xaeB`\x82')


def test_plots_on_a_full_disk_end_in_one_line_and_leave_no_truncated_png(
        tiny_disk: Path, bag4: Path, capsys) -> None:
    figs = tiny_disk / 'figs'
    assert main(['analyze', str(bag4), '--plots', str(figs)]) == 2  # was an OSError traceback
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'No space left on device' in err, err
    assert err.startswith('fara analyze: error: cannot write ')
    left = sorted(figs.iterdir())
    assert all(p.suffix == '.png' and _complete_png(p) for p in left), left


def test_json_on_a_full_disk_leaves_no_empty_file(tiny_disk: Path, bag4: Path, capsys) -> None:
    _fill(tiny_disk, leave=0)
    path = tiny_disk / 'metrics.json'
    assert main(['analyze', str(bag4), '--json', str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'No space left on device' in err, err
    assert sorted(p.name for p in tiny_disk.iterdir()) == ['filler']  # was a 0-byte file


def test_a_failed_rewrite_keeps_the_old_file(tiny_disk: Path) -> None:
    path = tiny_disk / 'metrics.json'
    path.write_text('{"old": true}')
    _fill(tiny_disk, leave=0)
    with pytest.raises(Exception, match='No space left on device'):
        write_text_atomically(path, 'x' * 100_000)
    assert path.read_text() == '{"old": true}'
    assert sorted(p.name for p in tiny_disk.iterdir()) == ['filler', 'metrics.json']


SIGTERM_WHILE_READING = '''
import os, signal, sys, time
from fara_analysis import bag

def read_bag(path):  # SIGTERM arrives while the bags are read
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)
    raise AssertionError('not interrupted')

bag.read_bag = read_bag
from fara_bringup.cli import main
sys.exit(main(sys.argv[1:]))
'''


def test_sigterm_ends_analyze_with_one_line_and_143(bag4: Path, tmp_path: Path) -> None:
    import sys

    proc = subprocess.run([sys.executable, '-c', SIGTERM_WHILE_READING, 'analyze', str(bag4),
                           '--json', str(tmp_path / 'm.json')],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 143, (proc.returncode, proc.stderr)  # was killed: -15, silent
    assert proc.stderr == 'fara analyze: interrupted by SIGTERM\n'
    assert list(tmp_path.iterdir()) == []
