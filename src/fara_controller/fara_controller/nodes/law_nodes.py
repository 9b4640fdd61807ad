"""``ros2 run fara_controller proposed|smc|nftsmc``: one controller node per law.

Each is the :class:`~fara_controller.nodes.controller_node.ControllerNode` named
``fara_<law>`` with ``controller`` fixed to its law (an override that wins over the
parameters file, so one ``config/controller.yaml`` serves them all). Several may run on the
same topics; the ``active`` parameter picks the one that publishes (``-p active:=false`` starts
one in standby; ``ros2 param set /fara_smc active true`` switches to it, the active one goes
standby by itself).
"""

from __future__ import annotations

from functools import partial

from rclpy.parameter import Parameter

from fara_common.ros.executor import run_node
from fara_controller.config import controller_specs
from fara_controller.nodes.controller_node import ControllerNode


def law_node(law: str, **kwargs: object) -> ControllerNode:
    """The controller node of ``law``, named ``fara_<law>``."""
    overrides = list(kwargs.pop('parameter_overrides', []))  # type: ignore[call-overload]
    overrides.append(Parameter('controller', value=law))  # last: it wins
    return ControllerNode(f'fara_{law}', parameter_overrides=overrides, **kwargs)


def _main(law: str, args: list[str] | None = None) -> None:
    run_node(partial(law_node, law), law, args, __doc__, controller_specs())


def proposed(args: list[str] | None = None) -> None:
    """Entry point ``proposed``: node ``fara_proposed``."""
    _main('proposed', args)


def smc(args: list[str] | None = None) -> None:
    """Entry point ``smc``: node ``fara_smc``."""
    _main('smc', args)


def nftsmc(args: list[str] | None = None) -> None:
    """Entry point ``nftsmc``: node ``fara_nftsmc``."""
    _main('nftsmc', args)
