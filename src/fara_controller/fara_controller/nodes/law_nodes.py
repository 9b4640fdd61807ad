"""``ros2 run fara_controller <law>``: one controller node per law, node ``fara_<law>``.

Each is the controller node (:mod:`fara_controller.nodes.controller_node`) with its law fixed:
``controller`` is not a parameter of these nodes (one ``config/controller.yaml`` serves them
all; its ``controller`` entry is ignored). Several may run on the same topics; the ``active``
parameter picks the one that publishes: ``-p active:=false`` starts one in standby, and
``ros2 param set /fara_smc active true`` switches to it (the active one goes standby by itself).

Every law of :data:`fara_controller.laws.LAWS` has one: a law of this package through its own
executable (named after the law; ``setup.py`` makes one per law module), any law, a plug-in's
included, through ``fara_controller --controller <law>``.
"""

from __future__ import annotations

from pathlib import Path
import sys
from typing import Any

from rclpy.parameter import Parameter

from fara_common.contract import CONTROLLER_NODE, law_node_name
from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec
from fara_common.ros.executor import run_node
from fara_controller.config import GAIN_GROUPS, controller_specs
from fara_controller.laws import LAWS
from fara_controller.nodes.controller_node import ControllerNode
from fara_controller.nodes.controller_node import __doc__ as controller_doc
from fara_controller.nodes.options import law_help, law_option

FIXED = 'controller'
"""The parameter a per-law node fixes (to its law)."""


def law_node_specs(law: str) -> list[ParamSpec]:
    """The parameters of the node of ``law`` that its help and docs show: the controller's,
    without ``controller`` and without the other laws' gains (it declares those too, so that
    one ``config/controller.yaml`` serves every node)."""
    others = tuple(f'{name}.' for name in GAIN_GROUPS if name != law)
    return [s for s in controller_specs() if s.name != FIXED and not s.name.startswith(others)]


def law_node(law: str, **kwargs: Any) -> ControllerNode:
    """The controller node of ``law``, named ``fara_<law>`` (``kwargs`` go to the node)."""
    if law not in LAWS:
        raise DomainError(f'no control law {law!r}; the laws are {", ".join(LAWS)}')
    overrides = list(kwargs.pop('parameter_overrides', []))
    overrides.append(Parameter(FIXED, value=law))  # last: it wins over a parameters file
    return ControllerNode(law_node_name(law), parameter_overrides=overrides, fixed_law=True,
                          **kwargs)


HELP = """ROS 2 node {node}: the controller node with its law fixed to {label}: {summary}.

It takes the controller's parameters, but not controller, and this law's gains
({law}.*): config/controller.yaml serves every controller node. Several controller nodes may run
on the same topics; the active parameter picks the one that publishes: --ros-args -p
active:=false starts one in standby, and "ros2 param set /{node} active true" switches to it
(the active one goes standby by itself, without a bump: a standby node steps on every state).
"""


def help_text(law: str) -> str:
    """The node's ``--help`` text, in a user's words, with the law's own line."""
    spec = LAWS[law]
    return HELP.format(node=law_node_name(law), label=spec.label, summary=spec.summary, law=law)


def run_law_node(law: str, args: list[str] | None, executable: str) -> None:
    """The ``main()`` of the node of ``law``, run as ``executable``."""
    run_node(lambda: law_node(law), executable, args, help_text(law), law_node_specs(law),
             node_name=law_node_name(law))


def main(args: list[str] | None = None) -> None:
    """Entry point of the per-law executables: the law is the executable's name."""
    law = Path((sys.argv if args is None else args)[0]).name
    run_law_node(law, args, law)


def controller_main(args: list[str] | None = None) -> None:
    """Entry point ``fara_controller`` (``--ros-args --params-file config/controller.yaml``):
    the controller node, its law the ``controller`` parameter; ``fara_controller --controller LAW``
    runs the node of one law, ``fara_<law>``, instead."""
    law = law_option(args)
    if law is not None:
        run_law_node(law, args, f'{CONTROLLER_NODE} --controller {law}')
        return
    run_node(ControllerNode, CONTROLLER_NODE, args, controller_doc, controller_specs(),
             options=[law_help()])
