"""One node registry: the packages' console scripts, the config files, the parameter docs and
``fara run`` agree with :data:`fara_bringup.registry.NODES`."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

from fara_bringup import param_docs
from fara_bringup.config_files import CONFIG_FILES, config_dir
from fara_bringup.registry import BY_STEM, NODES, STOP_ORDER

ROOT = Path(__file__).resolve().parents[2]


def console_scripts(package: str) -> set[str]:
    """The ``console_scripts`` lines of ``src/<package>/setup.py`` (read, not run)."""
    tree = ast.parse((ROOT / 'src' / package / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return {' '.join(e.value.split()) for e in value.elts}
    return set()


def test_every_node_is_a_console_script_of_its_package() -> None:
    for info in NODES:
        assert info.entry_point in console_scripts(info.package), info


def test_every_node_class_and_main_exist() -> None:
    for info in NODES:
        module = importlib.import_module(info.module)
        assert callable(module.main)
        assert info.load_class().__name__ == info.node_class


def test_config_files_and_param_docs_follow_the_registry() -> None:
    assert CONFIG_FILES == {i.stem: i.config_file for i in NODES}
    for info in NODES:
        assert (config_dir() / info.config_file).is_file()
    assert {node for node, _, _ in param_docs.SOURCES} == {i.executable for i in NODES}


def test_stop_order_names_every_node_once() -> None:
    assert sorted(STOP_ORDER) == sorted(BY_STEM)
    assert STOP_ORDER[0] == 'plant' and STOP_ORDER[-1] == 'recorder'
