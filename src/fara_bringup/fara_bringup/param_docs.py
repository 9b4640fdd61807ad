"""docs/parameters.md and config/*.yaml, generated from the declared parameters (tests keep
them in step).

Usage::

    .venv/bin/python -m fara_bringup.param_docs                 # print docs/parameters.md
    .venv/bin/python -m fara_bringup.param_docs --write         # rewrite docs/parameters.md
    .venv/bin/python -m fara_bringup.param_docs --write-config  # rewrite config/*.yaml
"""

from __future__ import annotations

from pathlib import Path

from fara_bringup.registry import LAW_NODES, PARAMETER_NODES
from fara_common.parameters import ParamSpec
from fara_controller.laws import LAWS


def node_specs() -> list[tuple[str, list[ParamSpec]]]:
    """``(node, specs)`` of each node with parameters, in the docs' order
    (:data:`fara_bringup.registry.PARAMETER_NODES`)."""
    return [(info.node_name, info.param_specs()) for info in PARAMETER_NODES]


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    if isinstance(value, list):
        return '[' + ', '.join(_fmt(v) for v in value) + ']'
    return str(value)


PARAMETERS_INTRO = """\
# Parameters of the nodes

Generated from the declarations by `.venv/bin/python -m fara_bringup.param_docs --write`; a test
fails when this file and the code differ. Do not edit it by hand.

Every parameter is declared once, as a field of a frozen dataclass
(`fara_common.parameters.param`) with its description, unit, bounds (inclusive `[a, b]` or
exclusive `(a, b)`), list length and choices. From that one declaration come:

- the ROS descriptors: `ros2 param describe /fara_controller proposed.rho1` shows the range;
- the validation, at start-up and on every `ros2 param set`: type, finiteness, bounds, length,
  choices, then the rules that tie several fields (e.g. odd `q`, `p` with `1 < q/p < 2`). The
  whole candidate set is checked, including the constants derived from it, before anything is
  applied; a rejected set keeps the old values and returns the reason, which names the
  parameter and the rule;
- the parameter files `config/*.yaml` (`--write-config`) and the tables below.

NaN is never accepted, infinities nowhere, and every number has a documented maximum, chosen so
that every accepted value is physically meaningful and keeps the loop finite
(`fara_common/limits.py` gives each ceiling and the measurement behind it;
`test/common/test_parameter_safety.py` runs the loop at every declared extreme). Parameters
marked read-only are fixed at start-up; the others can be changed while the node runs.
Units: rad, rad/s, N m, s; an empty unit is a dimensionless number, a name or a flag.

The per-law executables {executables} (nodes {nodes}) take the parameters of
`fara_controller` with `controller` fixed to their law.
"""


def _and(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ', '.join(items[:-1]) + ' and ' + items[-1]


def markdown() -> str:
    """The text of docs/parameters.md."""
    lines = [PARAMETERS_INTRO.rstrip().format(
        executables=_and([f'`{n.executable}`' for n in LAW_NODES.values() if not n.arguments]),
        nodes=_and([f'`{n.node_name}`' for n in LAW_NODES.values() if not n.arguments]))]
    merged: dict[str, list[ParamSpec]] = {}
    for node, found in node_specs():
        merged.setdefault(node, []).extend(found)
    for node, found in merged.items():
        lines += ['', f'## {node}', '',
                  '| parameter | default | unit | range | description |', '|---|---|---|---|---|']
        for s in found:
            desc = s.description + (' (read-only)' if s.read_only else '')
            desc = desc.replace('|', '\\|')  # a bare | would end the table cell
            lines.append(f'| `{s.name}` | `{_fmt(s.default)}` | {s.unit} | '
                         f'{s.rule_text()} | {desc} |')
    return '\n'.join(lines) + '\n'


def parameters_path() -> Path:
    """docs/parameters.md of the repository (beside config/)."""
    from fara_studies.config_files import config_dir

    return config_dir().resolve().parent / 'docs' / 'parameters.md'


CONFIG_HEADERS = {
    'plant': '# Parameters of fara_plant (fara_sim): Section 4.1 of the paper; the initial'
             ' state is\n'
             '# our choice (the paper gives none). Generated: python -m fara_bringup.param_docs'
             ' --write-config\n'
             '# Use: ros2 run fara_sim fara_plant --ros-args --params-file config/plant.yaml\n',
    'observer': '# Parameters of fara_observer: the USOSMDO of eq 9 with the gains of Table 2\n'
                '# (gamma = 2 sqrt(20)). Generated: python -m fara_bringup.param_docs'
                ' --write-config\n'
                '# Use: ros2 run fara_observer fara_observer --ros-args --params-file'
                ' config/observer.yaml\n',
    'recorder': '# Parameters of fara_recorder: records the suite\'s topics (docs/interfaces.md)'
                ' into a rosbag2 bag\n# with MCAP storage. All parameters are read-only (they'
                ' fix the bag at start-up).\n# Generated: python -m fara_bringup.param_docs'
                ' --write-config\n'
                '# Use: ros2 run fara_recorder fara_recorder --ros-args --params-file'
                ' config/recorder.yaml \\\n#        -p bag_path:=runs/proposed\n',
    'controller': '# Parameters of fara_controller. The gains of each law:\n'
                  + ''.join(f'#   {name}.*: {spec.gains_source}\n' for name, spec in LAWS.items())
                  + '# Generated: python -m fara_bringup.param_docs --write-config\n'
                  '# Use: ros2 run fara_controller fara_controller --ros-args --params-file'
                  ' config/controller.yaml\n',
}
"""Header comment of each generated parameter file."""

NODE_OF_CONFIG = {info.config_stem: info.node_name for info in PARAMETER_NODES}


def _yaml_value(v: object) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return '[' + ', '.join(_yaml_value(x) for x in v) + ']'
    if isinstance(v, str):
        return v if v.isidentifier() else "'" + v.replace("'", "''") + "'"
    return str(v)


def config_yaml(name: str) -> str:
    """The text of ``config/<name>.yaml``: every declared parameter of the node with its
    default, under ``/**: ros__parameters:``, dotted names as nested groups."""
    found: list[ParamSpec] = []
    for node, group in node_specs():
        if node == NODE_OF_CONFIG[name]:
            found += group
    lines = [CONFIG_HEADERS[name].rstrip(), '/**:', '  ros__parameters:']
    groups: dict[str, list[tuple[str, ParamSpec]]] = {}
    for s in found:
        if '.' in s.name:
            g, leaf = s.name.split('.', 1)
            groups.setdefault(g, []).append((leaf, s))
            continue
        lines += [f'    # {s.full_description}', f'    {s.name}: {_yaml_value(s.default)}']
    for g, items in groups.items():
        lines.append(f'    {g}:')
        for leaf, s in items:
            lines += [f'      # {s.full_description}', f'      {leaf}: {_yaml_value(s.default)}']
    return '\n'.join(lines) + '\n'


if __name__ == '__main__':
    import sys

    if '--write-config' in sys.argv[1:]:
        from fara_studies.config_files import config_dir

        for name in CONFIG_HEADERS:
            (config_dir() / f'{name}.yaml').write_text(config_yaml(name), encoding='utf-8')
    if '--write' in sys.argv[1:]:
        parameters_path().write_text(markdown(), encoding='utf-8')
    if not {'--write', '--write-config'} & set(sys.argv[1:]):
        print(markdown(), end='')
