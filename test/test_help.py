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
    flat = ' '.join(text.split())  # a long heading is wrapped
    named = set(re.findall(r'/(\w+) NAME', flat)) | set(re.findall(r'node (fara_\w+)', flat))
    if exe in PARAMETER:  # a node with parameters: their list names the node to describe
        assert all(f'/{node} NAME' in flat for node in nodes)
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


def _internal_names() -> re.Pattern[str]:
    """Our own CamelCase class names, CONSTANT_NAMES and dotted module paths (``fara_sim.core``):
    words of the code, not of a user (a help names topics, parameters, commands and files)."""
    import ast

    root = Path(__file__).resolve().parents[1] / 'src'
    names: set[str] = set()
    for path in root.rglob('*.py'):
        for node in ast.parse(path.read_text(encoding='utf-8')).body:
            if isinstance(node, ast.ClassDef) and re.search(r'[a-z][A-Z]', node.name):
                names.add(node.name)
            targets = (node.targets if isinstance(node, ast.Assign) else
                       [node.target] if isinstance(node, ast.AnnAssign) else [])
            names |= {t.id for t in targets if isinstance(t, ast.Name)
                      and re.fullmatch(r'[A-Z][A-Z0-9]*_[A-Z0-9_]+', t.id)}
    packages = sorted(p.parent.name for p in root.glob('*/package.xml'))
    words = '|'.join(sorted(map(re.escape, names), key=len, reverse=True))
    return re.compile(rf'\b(?:{"|".join(packages)})\.[a-z_]\w*|\b(?:{words})\b')


HELPS = [*(['fara', *argv] for argv in CLI), ['fara_analyze'], *([exe] for exe in NODE_NAMES),
         ['fara_controller', '--controller', 'smc']]


@pytest.mark.parametrize('argv', HELPS, ids=' '.join)
def test_no_help_names_a_class_constant_or_module_of_the_code(argv: list[str]) -> None:
    """A user reads what a node does, not "fara_sim.core.PlantCore ... this class only moves
    data" or "COMMANDS_RELEASE_STATES states in a row" (18 such names were in the helps)."""
    path = Path(sys.executable).with_name(argv[0])
    proc = subprocess.run([str(path), *argv[1:], '--help'], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    found = sorted(set(_internal_names().findall(proc.stdout)))
    assert not found, f'{" ".join(argv)} --help names {found}'


def _parameters(text: str) -> list[str]:
    params = text[text.index('parameters of node'):]
    return re.findall(r'^  (\S+)\s+default ', params, re.MULTILINE)


@pytest.mark.parametrize('exe', sorted(set(NODE_NAMES) - {contract.RUN_WATCH_NODE}))
def test_a_node_help_lists_each_parameter_once(exe: str) -> None:
    """fara_control runs two nodes that both declare joints, stamp_reset_s and
    max_stamp_jump_s: its help listed them twice (each node takes the same value)."""
    path = Path(sys.executable).with_name(exe)
    names = _parameters(subprocess.run([str(path), '--help'], capture_output=True, text=True,
                                       timeout=60).stdout)
    assert names and len(names) == len(set(names)), names


@pytest.mark.parametrize('exe', ['fara_controller', COMPOSED[1]])
def test_the_controller_option_is_in_the_usage_and_explained(exe: str) -> None:
    path = Path(sys.executable).with_name(exe)
    text = subprocess.run([str(path), '--help'], capture_output=True, text=True,
                          timeout=60).stdout
    assert text.startswith(f'usage: {exe} [--controller LAW] [--ros-args')
    explained = re.search(r'^  --controller LAW  (.+)$', text, re.MULTILINE)
    assert explained and 'fara_LAW' in explained.group(1), text[:600]


def test_every_option_of_every_command_has_a_help_and_a_default_shown(capsys) -> None:
    """An option with a value and a default says the default in its help (``--noise``,
    ``--velocity-bits``, ``--epsilons``, ``--periods``, ``--controller`` did not); every
    option says what it does (``fara_run_watch --mode`` and ``--duration`` did not)."""
    import argparse

    from fara_bringup.cli import build_parser
    from fara_bringup.nodes import run_watch

    def parsers(p: argparse.ArgumentParser):
        yield p
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    yield from parsers(sub)

    missing = []
    for p in [*parsers(build_parser()), run_watch.build_parser()]:
        for a in p._actions:
            if not a.option_strings or a.help == argparse.SUPPRESS or isinstance(
                    a, argparse._HelpAction | argparse._VersionAction):
                continue
            where = f'{p.prog} {a.option_strings[0]}'
            if not a.help:
                missing.append(f'{where}: no help')
            elif (a.nargs != 0 and a.default not in (None, False, '') and not a.required
                  and 'default' not in a.help):
                missing.append(f'{where}: default {a.default!r} not shown')
    assert not missing, missing
