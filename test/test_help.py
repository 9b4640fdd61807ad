"""Every command's --help works and reads as plain text: fara, each sub-command, each study,
each node executable. No traceback, no Sphinx markup, and a node's help names its own node."""

from __future__ import annotations

from pathlib import Path
import re
import subprocess
import sys

import pytest

from fara_bringup.cli import COMMANDS, main
from fara_bringup.registry import COMPOSED, LAW_NODES, NODES
from fara_common import contract
from fara_studies.studies import STUDIES

MARKUP = re.compile(r':[a-z]+:`|``|`[^`\s][^`]*`_?|\.\. [a-z]+::')
"""Sphinx roles, inline literals, interpreted text and directives."""

NODE_NAMES: dict[str, set[str]] = {
    **{n.executable: {n.node_name} for n in (*NODES, *LAW_NODES.values())},
    contract.RUN_WATCH_NODE: {contract.RUN_WATCH_NODE},
    COMPOSED[1]: {contract.OBSERVER_NODE, contract.CONTROLLER_NODE},  # fara_control: both
}
"""Node executable -> the name of the node it starts (the registry's, which the nodes are
built with; test_registry checks it against setup.py, test_ros_law_nodes sees fara_proposed's
status on /diagnostics)."""

PARAMETER = {'fara_plant': 'command_timeout_s', 'fara_observer': 'xi2',
             'fara_controller': 'proposed.rho1', 'fara_recorder': 'bag_path',
             'proposed': 'proposed.rho1', 'smc': 'smc.kappa4', 'nftsmc': 'nftsmc.q',
             'ctc': 'ctc.kp', 'fara_control': 'xi2'}
"""A parameter each node's --help must list."""


def _console_scripts() -> set[str]:
    """The console scripts the packages' setup.py made (as installed: the per-law ones are
    generated from the law modules)."""
    from importlib import metadata

    root = Path(__file__).resolve().parents[1] / 'src'
    return {ep.name for setup in root.glob('*/setup.py')
            for ep in metadata.distribution(setup.parent.name).entry_points
            if ep.group == 'console_scripts'}


def _help(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    assert exc.value.code == 0, out.err
    assert out.err == ''
    return out.out


def _plain(text: str) -> None:
    assert 'Traceback' not in text
    found = MARKUP.findall(text)
    assert not found, f'Sphinx markup in --help: {found}'


CLI = [[], *[[c] for c in COMMANDS], *[['study', s] for s in STUDIES]]


@pytest.mark.parametrize('argv', CLI, ids=lambda a: ' '.join(['fara', *a]))
def test_every_fara_command_has_a_plain_help(argv: list[str], capsys) -> None:
    text = _help([*argv, '--help'], capsys)
    assert text.startswith('usage: fara')
    _plain(text)


def test_fara_study_help_lists_every_study(capsys) -> None:
    text = _help(['study', '--help'], capsys)  # ended in a traceback ("+20 % mass")
    for name in STUDIES:
        assert name in text


PROGRAMS = {'fara', 'fara_analyze'}
"""The console scripts that are programs, not nodes."""


def test_every_node_executable_is_covered() -> None:
    assert _console_scripts() - PROGRAMS == set(NODE_NAMES)


def test_fara_analyze_has_the_help_of_fara_analyze() -> None:
    path = Path(sys.executable).with_name('fara_analyze')
    proc = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr == '', proc.stderr
    assert proc.stdout.startswith('usage: fara_analyze [-h]')
    _plain(proc.stdout)
    assert 'fara_analyze runs/smc runs/proposed' in proc.stdout  # its examples name it
    assert 'fara analyze' not in proc.stdout


@pytest.mark.parametrize('exe', sorted(NODE_NAMES))
def test_every_node_executable_has_a_plain_help_naming_its_node(exe: str) -> None:
    path = Path(sys.executable).with_name(exe)
    proc = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    assert text.startswith(f'usage: {exe} ')
    _plain(text + proc.stderr)
    nodes = NODE_NAMES[exe]
    named = set(re.findall(r'/(\w+) NAME', text)) | set(re.findall(r'node (fara_\w+)', text))
    if exe in PARAMETER:  # a node with parameters: their list names the node to describe
        assert all(f'/{node} NAME' in text for node in nodes)
        assert PARAMETER[exe] in text
    assert named <= nodes, f'{exe} --help names node(s) {named}, but its nodes are {nodes}'


@pytest.mark.parametrize('law', sorted(LAW_NODES))
def test_a_law_executable_does_not_offer_to_change_its_law(law: str) -> None:
    path = Path(sys.executable).with_name(law)
    text = subprocess.run([str(path), '--help'], capture_output=True, text=True,
                          timeout=60).stdout
    params = text[text.index('parameters of node'):]
    assert not re.search(r'^\s+controller\s+default', params, re.MULTILINE)
    assert "the controller's parameters, but not controller" in ' '.join(text.split())
    # its own gains, none of another law's (the node declares them all for one config file)
    gains = set(re.findall(r'^\s+(\w+)\.\w+\s+default', params, re.MULTILINE))
    assert gains == {law}
