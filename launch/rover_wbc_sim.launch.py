"""Start the simulated rover (sim_bridge) and the whole-body controller (wbc_node).

Usage on a full ROS 2 Jazzy install::

    ros2 launch rover_wbc rover_wbc_sim.launch.py
    ros2 launch rover_wbc rover_wbc_sim.launch.py time_mode:=lockstep terrain:=soil

In lockstep mode the controller runs one cycle per simulated state
(``loop.trigger: state``) on simulated time; in realtime mode it runs its
1 kHz wall-clock timer.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription


def _nodes(context):
    """Return the two nodes, configured from the launch arguments."""
    share = get_package_share_directory('rover_wbc')
    time_mode = LaunchConfiguration('time_mode').perform(context)
    lockstep = time_mode == 'lockstep'
    sim = Node(
        package='rover_wbc',
        executable='sim_bridge',
        name='sim_bridge',
        output='screen',
        parameters=[
            os.path.join(share, 'config', 'sim_bridge.yaml'),
            {
                'time_mode': time_mode,
                'terrain': LaunchConfiguration('terrain').perform(context),
            },
        ],
    )
    controller = Node(
        package='rover_wbc',
        executable='wbc_node',
        name='wbc_node',
        output='screen',
        parameters=[
            os.path.join(share, 'config',
                         LaunchConfiguration('controller_config').perform(context)),
            {'use_sim_time': lockstep, 'loop.trigger': 'state' if lockstep else 'timer'},
        ],
    )
    return [sim, controller]


def generate_launch_description():
    """Declare the arguments and the two nodes."""
    return LaunchDescription([
        DeclareLaunchArgument('time_mode', default_value='realtime',
                              choices=['realtime', 'lockstep'],
                              description='sim_bridge time mode'),
        DeclareLaunchArgument('terrain', default_value='rigid',
                              description='sim_bridge terrain preset (rigid, soil)'),
        DeclareLaunchArgument('controller_config', default_value='sim.yaml',
                              description='wbc_node parameter file in share/rover_wbc/config'),
        OpaqueFunction(function=_nodes),
    ])
