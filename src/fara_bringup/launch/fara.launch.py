"""Launch the FARA-AT2 suite with a full ROS 2 install: plant, observer, controller, recorder.

    ros2 launch fara_bringup fara.launch.py controller:=proposed mode:=lockstep bag:=/tmp/run1

Arguments: ``controller`` (proposed | smc | nftsmc), ``mode`` (lockstep | realtime),
``bag`` (output directory; empty: no recorder). Parameters come from
``share/fara_bringup/config/*.yaml``, the same files ``fara run`` uses. In lockstep the plant
publishes /clock and every other node runs with ``use_sim_time``.

(Not exercised by the test suite: the PyPI ROS wheels this project builds on ship no
``launch``. ``fara run --processes`` starts the same four executables the same way.)
"""

from __future__ import annotations

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def _nodes(context, *args, **kwargs):
    config = os.path.join(get_package_share_directory('fara_bringup'), 'config')
    mode = LaunchConfiguration('mode').perform(context)
    controller = LaunchConfiguration('controller').perform(context)
    bag = LaunchConfiguration('bag').perform(context)
    sim_time = {'use_sim_time': mode == 'lockstep'}
    nodes = [
        Node(package='fara_sim', executable='fara_plant', name='fara_plant',
             parameters=[os.path.join(config, 'plant.yaml'), {'mode': mode}]),
        Node(package='fara_observer', executable='fara_observer', name='fara_observer',
             parameters=[os.path.join(config, 'observer.yaml'), sim_time]),
        Node(package='fara_controller', executable='fara_controller', name='fara_controller',
             parameters=[os.path.join(config, 'controller.yaml'), sim_time,
                         {'controller': controller}]),
    ]
    if bag:
        nodes.append(Node(package='fara_bringup', executable='fara_recorder', name='fara_recorder',
                          parameters=[os.path.join(config, 'recorder.yaml'), sim_time,
                                      {'bag_path': bag}]))
    return nodes


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        DeclareLaunchArgument('controller', default_value='proposed',
                              description='control law: proposed, smc or nftsmc'),
        DeclareLaunchArgument('mode', default_value='lockstep',
                              description='plant mode: lockstep (publishes /clock) or realtime'),
        DeclareLaunchArgument('bag', default_value='',
                              description='record a rosbag2 MCAP bag into this directory'),
        OpaqueFunction(function=_nodes),
    ])
