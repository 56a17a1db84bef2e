"""ROS 2 launch of the flexwing_ros tunnel graph: one process per node, all on /clock.

    ros2 launch flexwing_ros tunnel.launch.py config:=/path/to/config.yaml record:=true

``record:=true`` also starts ``ros2 bag record`` (MCAP) of every topic. flexwing_msgs must be built
in the same workspace (colcon build) for the custom types.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# structure last: it publishes the first /wing/state when it starts (docs/graph.md)
NODES = ("tunnel", "gust_generator", "aero", "fbg_interrogator", "adxl345", "sdt", "viz", "structure")


def generate_launch_description() -> LaunchDescription:
    default_config = os.path.join(get_package_share_directory("flexwing_ros"), "config", "meng2021.yaml")
    config = LaunchConfiguration("config")
    actions = [
        DeclareLaunchArgument("config", default_value=default_config, description="flexwing YAML config"),
        DeclareLaunchArgument("record", default_value="false", description="record every topic with ros2 bag"),
        DeclareLaunchArgument("bag", default_value="flexwing_run", description="ros2 bag output directory"),
        DeclareLaunchArgument("start_delay", default_value="3.0",
                              description="s the structure waits before publishing the first state (discovery)"),
    ]
    for name in NODES:
        params = {"config": config, "use_sim_time": True}
        if name == "structure":
            # each node is its own process: let every subscriber match before the first state goes out
            params["start_delay"] = LaunchConfiguration("start_delay")
        actions.append(Node(
            package="flexwing_ros", executable=f"flexwing_{name}", name=name, output="screen",
            parameters=[params],
        ))
    actions.append(ExecuteProcess(
        cmd=["ros2", "bag", "record", "-a", "-s", "mcap", "-o", LaunchConfiguration("bag"), "--use-sim-time"],
        condition=IfCondition(LaunchConfiguration("record")), output="screen",
    ))
    return LaunchDescription(actions)
