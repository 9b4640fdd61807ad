"""Launch the observer and the controller for a robot (or another simulator): no plant, no
recorder, no supervisor.

    ros2 launch fara_bringup robot.launch.py controller:=proposed namespace:=arm \\
        params_file:=my_arm.yaml

The arm's driver publishes ``joint_states`` (q in rad, qd in rad/s, effort in N m, by joint
name) and takes ``effort_controller/commands`` (N m, ros2_control's
``JointGroupEffortController``), in the same namespace. Arguments: ``controller`` (the law),
``composed`` (true: both nodes in one process, ``fara_control``), ``namespace``,
``params_file`` (a parameter file read after each node's own: the robot's joints, gains,
torque limits) and ``use_sim_time`` (default false: the wall clock; true under a simulator
that publishes /clock). The nodes and their parameters come from
:func:`fara_bringup.bringup.launching.robot_nodes`; a node that exits shuts the launch down.

What the test suite exercises without ``launch``: the actions this description yields
(test/bringup/test_launch.py). Not exercised here: a real ``ros2 launch`` or a real robot.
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
    from fara_bringup.bringup.launching import robot_nodes

    def arg(name: str) -> str:
        return LaunchConfiguration(name).perform(context)

    config = Path(get_package_share_directory('fara_bringup')) / 'config'
    actions = []
    for launched in robot_nodes(arg('controller'), config, arg('namespace'),
                                arg('params_file'), arg('use_sim_time'),
                                composed=arg('composed').lower() in ('true', '1')):
        node = Node(**launched.node_kwargs())
        actions += [node, RegisterEventHandler(OnProcessExit(
            target_action=node, on_exit=[Shutdown(reason=f'{launched.executable} exited')]))]
    return actions


def generate_launch_description() -> LaunchDescription:
    from fara_controller.laws import LAWS

    return LaunchDescription([
        DeclareLaunchArgument('controller', default_value='proposed',
                              description=f'control law: {", ".join(LAWS)}'),
        DeclareLaunchArgument('composed', default_value='false',
                              description='true: the observer and the controller in one '
                              'process (fara_control)'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='the robot\'s namespace (joint_states and '
                              'effort_controller/commands under it)'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='a parameter file read after each node\'s own '
                              '(joints, gains, torque limits of the robot)'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='true under a simulator that publishes /clock'),
        OpaqueFunction(function=_nodes),
    ])
