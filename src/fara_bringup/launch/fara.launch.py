"""Launch the FARA-AT2 suite with a full ROS 2 install: the run of ``fara run --processes``.

    ros2 launch fara_bringup fara.launch.py controller:=smc mode:=lockstep duration:=30 \\
        bag:=/tmp/run1

Arguments: ``controller`` (a law of ``fara_controller.laws.LAWS``), ``mode`` (lockstep | realtime),
``duration`` (s: simulated in lockstep, wall in realtime), ``bag`` (output directory; empty:
no recorder), ``composed`` (true: the observer and the controller in one process,
``fara_control``, as ``fara run --processes --composed``). The nodes, their order and their
parameters come from the same place as ``fara run``'s: :data:`fara_bringup.registry.NODES` and
:func:`fara_bringup.bringup.run_parameters` (``mode``, ``stop_after_s = duration``, the step-0
gate ``min_subscribers`` and ``gate_node``, ``use_sim_time``, ``controller``, ``bag_path``) on
top of ``share/fara_bringup/config/<node>.yaml``. ``fara_run_watch`` plays the part of
``fara run``'s monitor: it opens the plant's step-0 gate once every node is connected, checked
by name (so step 0 is not lost), and exits when the run is done; its exit, or any node's, shuts
the launch down (SIGINT to every node at once, which they handle: the bag is closed).

What the test suite exercises without ``launch`` (not on PyPI): the actions and parameters
this description yields, with stand-in ``launch``/``launch_ros`` modules
(test/bringup/test_launch.py). Not exercised here: a real ``ros2 launch``.
"""

from __future__ import annotations

import os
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

RECORDER_SIGTERM_TIMEOUT_S = '30'
"""The recorder may need a few seconds to write a long bag's summary after the SIGINT."""


def _nodes(context, *args, **kwargs):
    from fara_bringup.bringup import (
        RunRequest,
        check_launch_request,
        composed_arguments,
        run_parameters,
    )
    from fara_bringup.registry import COMPOSED, COMPOSED_STEMS, NODES
    from fara_common.contract import RUN_WATCH_NODE

    config = os.path.join(get_package_share_directory('fara_bringup'), 'config')
    mode = LaunchConfiguration('mode').perform(context)
    controller = LaunchConfiguration('controller').perform(context)
    duration = LaunchConfiguration('duration').perform(context)
    bag = LaunchConfiguration('bag').perform(context)
    composed = LaunchConfiguration('composed').perform(context).lower() in ('true', '1')
    req = RunRequest(controller, mode, float(duration), Path(bag) if bag else None,
                     config_dir=Path(config), composed=composed)
    check_launch_request(req)
    actions = []
    if composed:  # observer and controller: one process, the same arguments as fara run's
        package, executable, _ = COMPOSED
        node = Node(package=package, executable=executable,
                    arguments=composed_arguments(req), output='screen')
        actions += [node, RegisterEventHandler(OnProcessExit(
            target_action=node, on_exit=[Shutdown(reason=f'{executable} exited')]))]
    for info in NODES:
        if (info.stem == 'recorder' and req.bag is None) or (
                composed and info.stem in COMPOSED_STEMS):
            continue
        extra = {'sigterm_timeout': RECORDER_SIGTERM_TIMEOUT_S} if info.stem == 'recorder' else {}
        node = Node(package=info.package, executable=info.executable, name=info.node_name,
                    parameters=[os.path.join(config, info.config_file),
                                run_parameters(req, info.stem)],
                    output='screen', **extra)
        actions += [node, RegisterEventHandler(OnProcessExit(
            target_action=node, on_exit=[Shutdown(reason=f'{info.executable} exited')]))]
    watch = Node(package='fara_bringup', executable=RUN_WATCH_NODE, name=RUN_WATCH_NODE,
                 arguments=['--mode', mode, '--duration', duration]
                 + ([] if req.bag is not None else ['--no-recorder']),
                 output='screen')
    actions += [watch, RegisterEventHandler(OnProcessExit(
        target_action=watch, on_exit=[Shutdown(reason='the run is done')]))]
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
        OpaqueFunction(function=_nodes),
    ])
