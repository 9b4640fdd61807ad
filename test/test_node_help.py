"""``<node executable> --help`` explains the node and lists its parameters; no node starts."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

import pytest

NODES = {
    'fara_plant': 'command_timeout_s',
    'fara_observer': 'xi2',
    'fara_controller': 'proposed.rho1',
    'fara_recorder': 'bag_path',
}


@pytest.mark.parametrize('exe, parameter', sorted(NODES.items()))
def test_help_lists_the_parameters_and_exits_0(exe: str, parameter: str) -> None:
    path = Path(sys.executable).with_name(exe)
    proc = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f'usage: {exe} ')
    assert parameter in proc.stdout
