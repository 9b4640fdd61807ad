"""One registry of executables: the packages' console scripts, the per-law nodes, the config
files, the parameter docs, the standby choices and ``fara run`` agree with
:mod:`fara_bringup.registry`."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pytest

from fara_bringup import param_docs
from fara_bringup.bringup import RunError, RunRequest, check_request
from fara_bringup.registry import (
    BY_STEM,
    COMPOSED_PROC,
    LAW_NODES,
    NODES,
    PARAMETER_NODES,
    STOP_ORDER,
    TOOLS,
    console_scripts,
)
from fara_common import contract
from fara_controller.laws import LAWS
from fara_studies.config_files import config_dir

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = tuple(sorted(p.parent.name for p in (ROOT / 'src').glob('*/package.xml')))


def setup_console_scripts(package: str) -> set[str]:
    """The ``console_scripts`` lines ``src/<package>/setup.py`` made, as installed (the
    per-law ones are generated from the law modules)."""
    return {f'{ep.name} = {ep.value}' for ep in metadata.distribution(package).entry_points
            if ep.group == 'console_scripts'}


@pytest.mark.parametrize('package', PACKAGES)
def test_each_setup_py_has_exactly_the_registry_s_console_scripts(package: str) -> None:
    assert setup_console_scripts(package) == console_scripts(package)


def test_every_law_has_a_node_named_after_it_that_the_contract_calls_a_controller() -> None:
    assert tuple(LAWS) == tuple(LAW_NODES)
    assert {'proposed', 'smc', 'ctc'} <= set(LAWS)  # the built-in laws, found as modules
    for law, info in LAW_NODES.items():
        assert info.executable == law and info.node_name == f'fara_{law}'
        assert contract.is_controller_node(f'/{info.node_name}')
    for other in contract.SUITE_NODES:  # fara_plant is no controller, whatever the pattern
        assert not contract.is_controller_node(f'/{other}')
    assert not contract.is_controller_node('/ns/fara_smc')  # another namespace: another system
    assert not contract.is_controller_node('/fara_smc', names=['fara_controller'])


def test_every_entry_point_builder_and_spec_function_exists() -> None:
    import importlib

    for info in (*NODES, *LAW_NODES.values()):
        module, _, func = info.main.partition(':')
        assert callable(getattr(importlib.import_module(module), func)), info
        assert callable(info.load_node()), info
        assert info.param_specs(), info
    for _, _, main in TOOLS:
        module, _, func = main.partition(':')
        assert callable(getattr(importlib.import_module(module), func))


def test_a_per_law_node_takes_its_name_and_fixes_its_law() -> None:
    """Not the ``controller`` parameter: the node's law is fixed."""
    names = {s.name for s in LAW_NODES['smc'].param_specs()}
    assert 'controller' not in names and 'active' in names
    assert {n for n in names if '.' in n} == {f'smc.{f}' for f in ('psi3', 'kappa3', 'kappa4')}
    others = {n for n in (s.name for s in BY_STEM['controller'].param_specs())
              if not n.startswith(tuple(f'{law}.' for law in LAWS))}
    assert others - names == {'controller'}


def test_config_files_and_param_docs_follow_the_registry() -> None:
    for info in (*NODES, *LAW_NODES.values()):
        assert (config_dir() / info.config_file).is_file()
    assert [node for node, _ in param_docs.node_specs()] == [
        i.node_name for i in PARAMETER_NODES]
    assert {i.node_name for i in PARAMETER_NODES} == {i.node_name for i in NODES}


def test_stop_order_names_every_node_once() -> None:
    assert sorted(STOP_ORDER) == sorted([*BY_STEM, COMPOSED_PROC])
    assert STOP_ORDER[0] == 'plant' and STOP_ORDER[-1] == 'recorder'


def test_standby_accepts_exactly_the_laws_with_a_node(tmp_path: Path) -> None:
    for law in LAW_NODES:
        if law != 'proposed':
            check_request(RunRequest('proposed', 'lockstep', 1.0, tmp_path / law,
                                     standby=(law,)))
    with pytest.raises(RunError, match='standby laws must be'):
        check_request(RunRequest('proposed', 'lockstep', 1.0, tmp_path / 'x',
                                 standby=('pid',)))
