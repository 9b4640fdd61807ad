"""``ros2 run fara_controller <law>``: one controller node per law, node ``fara_<law>``.

Each is the controller node (:mod:`fara_controller.nodes.controller_node`) with its law fixed:
``controller`` is not a parameter of these nodes (one ``config/controller.yaml`` serves them
all; its ``controller`` entry is ignored). Several may run on the same topics; the ``active``
parameter picks the one that publishes: ``-p active:=false`` starts one in standby, and
``ros2 param set /fara_smc active true`` switches to it (the active one goes standby by itself).
"""

from __future__ import annotations

from typing import Any

from rclpy.parameter import Parameter

from fara_common.contract import LAWS, law_node_name
from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec
from fara_common.ros.executor import run_node
from fara_controller.config import controller_specs
from fara_controller.nodes.controller_node import ControllerNode

FIXED = 'controller'
"""The parameter a per-law node fixes (to its law)."""


def law_node_specs() -> list[ParamSpec]:
    """The parameters of a per-law node: the controller's, without ``controller``."""
    return [s for s in controller_specs() if s.name != FIXED]


def law_node(law: str, **kwargs: Any) -> ControllerNode:
    """The controller node of ``law``, named ``fara_<law>`` (``kwargs`` go to the node)."""
    if law not in LAWS:
        raise DomainError(f'no control law {law!r}; the laws are {", ".join(LAWS)}')
    overrides = list(kwargs.pop('parameter_overrides', []))
    overrides.append(Parameter(FIXED, value=law))  # last: it wins over a parameters file
    return ControllerNode(law_node_name(law), parameter_overrides=overrides, fixed_law=True,
                          **kwargs)


def _main(law: str, args: list[str] | None) -> None:
    run_node(lambda: law_node(law), law, args, __doc__, law_node_specs(),
             node_name=law_node_name(law))


def proposed_node(**kwargs: Any) -> ControllerNode:
    """Node ``fara_proposed``."""
    return law_node('proposed', **kwargs)


def smc_node(**kwargs: Any) -> ControllerNode:
    """Node ``fara_smc``."""
    return law_node('smc', **kwargs)


def nftsmc_node(**kwargs: Any) -> ControllerNode:
    """Node ``fara_nftsmc``."""
    return law_node('nftsmc', **kwargs)


def ctc_node(**kwargs: Any) -> ControllerNode:
    """Node ``fara_ctc`` (the computed-torque PD baseline, not in the paper)."""
    return law_node('ctc', **kwargs)


def proposed(args: list[str] | None = None) -> None:
    """Entry point ``proposed``: node ``fara_proposed``."""
    _main('proposed', args)


def smc(args: list[str] | None = None) -> None:
    """Entry point ``smc``: node ``fara_smc``."""
    _main('smc', args)


def nftsmc(args: list[str] | None = None) -> None:
    """Entry point ``nftsmc``: node ``fara_nftsmc``."""
    _main('nftsmc', args)


def ctc(args: list[str] | None = None) -> None:
    """Entry point ``ctc``: node ``fara_ctc``."""
    _main('ctc', args)
