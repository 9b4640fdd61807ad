"""config/*.yaml, the declared parameters and docs/parameters.md cannot drift apart."""

from __future__ import annotations

from pathlib import Path

import pytest

from fara_bringup import param_docs
from fara_common.parameters import ROS_BUILTIN, specs
from fara_controller.config import controller_specs
from fara_observer.config import observer_specs
from fara_recorder.nodes.recorder_node import RecorderConfig
from fara_sim.plant import PlantConfig
from fara_sim.plant.node_config import PlantNodeConfig
from fara_studies.config_files import config_dir, read_config

ROOT = Path(__file__).resolve().parents[1]
DECLARED = {
    'plant': specs(PlantConfig) + specs(PlantNodeConfig),
    'observer': observer_specs(),
    'controller': controller_specs(),
    'recorder': specs(RecorderConfig),
}


def test_every_config_file_is_generated() -> None:
    files = {p.stem for p in config_dir().glob('*.yaml')}
    assert files == set(DECLARED) == set(param_docs.CONFIG_HEADERS)


@pytest.mark.parametrize('node', sorted(DECLARED))
def test_config_file_holds_exactly_the_declared_parameters(node: str) -> None:
    values = read_config(node)
    declared = {s.name: s for s in DECLARED[node]}
    assert set(values) - ROS_BUILTIN == set(declared)
    assert values == {name: spec.default for name, spec in declared.items()}


@pytest.mark.parametrize('node', sorted(DECLARED))
def test_config_file_is_generated_from_the_declarations(node: str) -> None:
    text = (config_dir() / f'{node}.yaml').read_text()
    assert '/**:\n  ros__parameters:' in text
    assert text == param_docs.config_yaml(node), (
        f'config/{node}.yaml is stale: run python -m fara_bringup.param_docs --write-config')


def test_table2_gains_are_what_the_config_ships() -> None:
    ctl, obs = read_config('controller'), read_config('observer')
    table2 = {'proposed.psi1': 0.2, 'proposed.kappa1': 3.0, 'proposed.mu1': 1.4,
              'proposed.rho1': 0.6, 'proposed.psi2': 10.0, 'proposed.kappa2': 40.0,
              'proposed.rho2': 0.6}
    assert {k: ctl[k] for k in table2} == table2
    assert (obs['xi1'], obs['xi2']) == (3.0, 40.0)
    assert obs['gamma'] == pytest.approx(2 * 20**0.5)
    assert ctl['smc.kappa4'] == ctl['nftsmc.kappa6']  # "the same switching gain"


def test_parameters_md_is_generated_from_the_declarations() -> None:
    text = (ROOT / 'docs' / 'parameters.md').read_text()
    assert text == param_docs.markdown(), (
        'docs/parameters.md is stale: run .venv/bin/python -m fara_bringup.param_docs --write')
    missing = [s.name for specs_ in DECLARED.values() for s in specs_
               if f'| `{s.name}` |' not in text]
    assert not missing


def test_parameters_md_tables_have_five_columns_on_every_row() -> None:
    """A description with an unescaped | would split its row into more cells on GitHub."""
    rows = [line for line in (ROOT / 'docs' / 'parameters.md').read_text().splitlines()
            if line.startswith('| `')]
    assert rows
    bad = [r for r in rows if r.replace('\\|', '').count('|') != 6]
    assert not bad, bad
