"""The corridor demonstration graph for ROS installs with ``ros2 launch``.

    ros2 launch sensorimotor_prediction corridor_demo.launch.py seed:=0 output:=corridor_bag

Starts the recorder, the demonstrator and the sim bridge in lockstep, as ``corridor_demo`` does
on installs without launch (``sim_bridge/corridor_graph.py`` holds the one description both
read; ``test/system/test_executables.py`` checks that the nodes below match it).  The
demonstrator exits at the end of the route; stop the rest with Ctrl-C.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from sim_bridge.corridor_graph import node, PACKAGE

CONFIG = os.path.join(get_package_share_directory(PACKAGE), 'config')


def generate_launch_description():
    seed = ParameterValue(LaunchConfiguration('seed'), value_type=int)
    mode = LaunchConfiguration('mode')
    gui = ParameterValue(LaunchConfiguration('gui'), value_type=bool)
    recorder = node('bag_recorder')
    demonstrator = node('corridor_demonstrator')
    bridge = node('sim_bridge')
    return LaunchDescription([
        DeclareLaunchArgument('seed', default_value='0', description='seed of world and demo'),
        DeclareLaunchArgument('mode', default_value='lockstep', description='lockstep|realtime'),
        DeclareLaunchArgument('gui', default_value='false', description='pybullet GUI'),
        DeclareLaunchArgument('output', default_value='corridor_bag',
                              description='bag directory to create'),
        Node(package=PACKAGE, executable='bag_record', name='bag_recorder', output='screen',
             arguments=['-o', LaunchConfiguration('output'), *recorder['arguments']]),
        Node(package=PACKAGE, executable='corridor_demonstrator', name='corridor_demonstrator',
             output='screen',
             parameters=[os.path.join(CONFIG, demonstrator['config']),
                         demonstrator['parameters'], {'seed': seed}]),
        Node(package=PACKAGE, executable='sim_bridge', name='sim_bridge', output='screen',
             parameters=[os.path.join(CONFIG, bridge['config']), bridge['parameters'],
                         {'seed': seed, 'mode': mode, 'gui': gui}]),
    ])
