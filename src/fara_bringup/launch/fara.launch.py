"""Launch the FARA-AT2 suite with a full ROS 2 install: the run of ``fara run --processes``.

    ros2 launch fara_bringup fara.launch.py controller:=smc mode:=lockstep duration:=30 \\
        bag:=/tmp/run1

Arguments: ``controller`` (a law of ``fara_controller.laws.LAWS``), ``mode`` (lockstep | realtime),
``duration`` (s: simulated in lockstep, wall in realtime), ``bag`` (output directory; empty:
no recorder), ``composed`` (true: the observer and the controller in one process,
``fara_control``, as ``fara run --processes --composed``), ``namespace`` (every node and its
topics under it; ``/diagnostics`` and ``/clock`` stay global), ``params_file`` (a parameter
file read after each node's own) and ``use_sim_time`` (empty: as the mode needs; true or
false: the observer's and the controller's). The nodes, their order and their parameters
come from the same place as ``fara run``'s (:func:`fara_bringup.bringup.launching.run_nodes`:
:data:`fara_bringup.registry.NODES`, :func:`fara_bringup.bringup.run_parameters` on top of
``share/fara_bringup/config/<node>.yaml``). ``fara_run_watch`` plays the part of ``fara
run``'s monitor: it opens the plant's step-0 gate once every node is connected, checked by
name (so step 0 is not lost), and exits when the run is done; its exit, or any node's, shuts
the launch down (SIGINT to every node at once, which they handle: the bag is closed).

What the test suite exercises without ``launch`` (not on PyPI): the actions and parameters
this description yields, with stand-in ``launch``/``launch_ros`` modules, and the processes
they describe, started as ``launch_ros`` would (test/bringup/test_launch.py). Not exercised
here: a real ``ros2 launch``.
"""

from __future__ import annotations

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch.actions import (
    DeclareLaunchArgument,
    OpaqueFunction,
    RegisterEventHandler,
    Shutdown,
)
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def _nodes(context, *args, **kwargs):
    from fara_bringup.bringup import RunRequest
    from fara_bringup.bringup.launching import run_nodes
    from fara_common.contract import RUN_WATCH_NODE

    def arg(name: str) -> str:
        return LaunchConfiguration(name).perform(context)

    config = Path(get_package_share_directory('fara_bringup')) / 'config'
    bag = arg('bag')
    req = RunRequest(arg('controller'), arg('mode'), float(arg('duration')),
                     Path(bag) if bag else None, config_dir=config,
                     composed=arg('composed').lower() in ('true', '1'))
    actions = []
    for launched in run_nodes(req, config, arg('namespace'), arg('params_file'),
                              arg('use_sim_time')):
        node = Node(**launched.node_kwargs())
        why = ('the run is done' if launched.executable == RUN_WATCH_NODE
               else f'{launched.executable} exited')
        actions += [node, RegisterEventHandler(OnProcessExit(
            target_action=node, on_exit=[Shutdown(reason=why)]))]
    return actions


def generate_launch_description() -> LaunchDescription:
    from fara_common.contract import LOCKSTEP, MODES
    from fara_controller.laws import LAWS

    return LaunchDescription([
        DeclareLaunchArgument('controller', default_value='proposed',
                              description=f'control law: {", ".join(LAWS)}'),
        DeclareLaunchArgument('mode', default_value=LOCKSTEP,
                              description=f'plant mode: {" or ".join(MODES)} (lockstep '
                              'publishes /clock)'),
        DeclareLaunchArgument('duration', default_value='30.0',
                              description='length of the run in s (simulated in lockstep)'),
        DeclareLaunchArgument('bag', default_value='',
                              description='record a rosbag2 MCAP bag into this directory'),
        DeclareLaunchArgument('composed', default_value='false',
                              description='true: the observer and the controller in one '
                              'process (fara_control)'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='run every node in this namespace (its topics '
                              'too; /diagnostics and /clock stay global)'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='a parameter file read after each node\'s own '
                              '(a /** section reaches every node)'),
        DeclareLaunchArgument('use_sim_time', default_value='',
                              description='the observer\'s and controller\'s use_sim_time '
                              '(empty: as the mode needs, true in lockstep)'),
        OpaqueFunction(function=_nodes),
    ])
