"""fara_run_watch: the supervisor of a launched run (what fara run --processes does from its
monitor node), so that ros2 launch fara_bringup fara.launch.py ends by itself.

    ros2 run fara_bringup fara_run_watch --mode lockstep --duration 30 [--no-recorder]

It waits until every node of the run is on the graph by name (each recorded topic with its
publisher and the recorder, the loop's links with their subscribers), then opens the gate: a
node named ``fara_run_gate`` subscribes ``/joint_states``, which the lockstep plant waits for
(its ``gate_node``), so step 0 is published only once everyone listens, exactly as in
``fara run`` (:mod:`fara_bringup.bringup.gate`). It exits 0 once
the run is done (lockstep: the plant's state at ``duration``, plus 0.5 s for the recorder to
take what is in flight; realtime: ``duration`` wall seconds), and 2 with one line if the loop
stalls or another system publishes on the loop's topics. The launch file turns its exit into
a ``Shutdown`` of the whole launch. SIGINT/SIGTERM (the launch's own Ctrl-C) exit 0.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
import sys
import time

from fara_common.contract import MODES
from fara_common.contract import RUN_WATCH_NODE as NODE_NAME


def build_parser() -> argparse.ArgumentParser:
    """The watch's options (the launch file gives them)."""
    from fara_bringup.commands.argtypes import duration

    p = argparse.ArgumentParser(prog=NODE_NAME, description=__doc__.split('\n\n')[0])
    p.add_argument('--mode', choices=MODES, default=MODES[0],
                   help='the run\'s plant mode, as the launch gives it (default: %(default)s)')
    p.add_argument('--duration', type=duration, default=30.0, metavar='SECONDS',
                   help='the run ends after this many simulated seconds (lockstep) or wall '
                   'seconds (realtime) (default: %(default)s)')
    p.add_argument('--no-recorder', action='store_true',
                   help='the launch records no bag (bag:=\'\')')
    return p


def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    from fara_common.ros.usage import user_args

    return build_parser().parse_args(user_args(argv))


def main(argv: Sequence[str] | None = None) -> int:
    args = parse(argv)
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from fara_bringup.bringup import Run, RunError, RunRequest
    from fara_bringup.bringup.graph_watch import ForeignWatch
    from fara_bringup.bringup.processes import ProcessWatch, watch_graph
    from fara_bringup.bringup.request import control_period_s, loop_publishers
    from fara_common.ros.executor import make_executor
    from fara_common.ros.signals import Interrupted, StopRequest, die_with_parent

    ros_args = list(sys.argv if argv is None else argv)
    with StopRequest() as stop:
        if not die_with_parent():
            return 0
        rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
        node = Node(NODE_NAME)
        executor = make_executor()
        executor.add_node(node)
        # bag: only whether a recorder runs matters here (the watch writes nothing)
        req = RunRequest('', args.mode, args.duration,
                         None if args.no_recorder else Path('recorded'))
        status = 0
        try:
            own = loop_publishers(req)
            foreign = ForeignWatch(node, lambda: own)
            watch = ProcessWatch(executor, node, {}, control_period_s(req), req.mode)
            sim_s, wall = watch_graph(Run(req, stop), node, watch, foreign)
            end = time.monotonic() + 0.5  # the recorder takes what is in flight
            while time.monotonic() < end:
                watch.spin()
            node.get_logger().info(f'run done: {sim_s:.3f} s in {wall:.2f} s wall; shutting '
                                   'the launch down')
        except Interrupted:
            pass
        except RunError as exc:
            print(f'{NODE_NAME}: error: {exc}', file=sys.stderr)
            status = 2
        finally:
            executor.remove_node(node)
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
