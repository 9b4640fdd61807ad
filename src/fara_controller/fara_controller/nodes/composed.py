"""``ros2 run fara_controller fara_control``: the observer and a controller in one process, on
one executor, as a component container would run them.

On a robot the state comes from ros2_control's joint_state_broadcaster and the commands go to
its JointGroupEffortController (remap ``joint_states`` and ``effort_controller/commands`` as
for the separate nodes). In one process each message between the two nodes is a delivery in
the process (tens of microseconds) instead of one between processes (about 100 microseconds of
CPU on the project's 2-core VM, with two context switches: bench/dds_floor.py), and the
state, the estimate and the command are handled one after the other on one thread, in the
order they arrive.

The nodes are the separate executables' (``fara_observer`` and ``fara_controller``, or with
``--controller LAW`` the node of that law, named ``fara_LAW``) with the same parameters, topics and
/diagnostics. Both take the command line's ``--ros-args``: every ``--params-file`` and ``-p``
reaches both nodes and each takes the parameters it declares (the suite's files can be given
together; a name both declare, such as ``joints``, gets one value for both).

    ros2 run fara_controller fara_control --ros-args \\
        --params-file config/observer.yaml --params-file config/controller.yaml
"""

from __future__ import annotations

import sys

from fara_common.contract import CONTROLLER_NODE, OBSERVER_NODE, law_node_name
from fara_common.ros.executor import run_nodes
from fara_common.ros.usage import exit_on_help

NAME = 'fara_control'


def main(args: list[str] | None = None) -> None:
    """Entry point ``fara_control`` (``--controller LAW`` for a per-law controller node)."""
    from fara_controller.config import controller_specs
    from fara_controller.nodes.controller_node import ControllerNode
    from fara_controller.nodes.law_nodes import law_node, law_node_specs
    from fara_controller.nodes.options import law_help, law_option
    from fara_observer.config import observer_specs
    from fara_observer.nodes.observer_node import ObserverNode

    argv = sys.argv if args is None else args
    law = law_option(argv)
    specs = [*observer_specs(), *(law_node_specs(law) if law else controller_specs())]
    controller = law_node_name(law) if law else CONTROLLER_NODE
    shown = f'{NAME} --controller {law}' if law else NAME
    exit_on_help(argv, shown, __doc__ or '', specs, f'{OBSERVER_NODE} or /{controller}',
                 [] if law else [law_help()])
    # rclpy reads only what follows --ros-args: --controller stays ours
    run_nodes([ObserverNode, (lambda: law_node(law)) if law else ControllerNode], NAME, argv)


if __name__ == '__main__':
    main()
