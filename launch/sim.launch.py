"""Launch all four nodes: server, collector, the PyBullet sim bridge and the bottle detector.

The sim bridge runs with ``auto_mark_collisions`` true: a collided rollout is marked negative
without a person. Arguments: ``namespace`` (default ``pndmp``), ``data_dir`` (default
``~/.ros/pndmp``), ``params_file`` (default the package's ``config/pndmp.yaml``),
``retrain_on_negative`` (default false), ``camera_rate`` (Hz, default 2.0), ``rviz`` (default
false: start rviz2 in the namespace with the package's ``config/pndmp.rviz``; rviz2 is looked
up only when true, so the launch works where it is not installed).

    ros2 launch pndmp sim.launch.py rviz:=true
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    """pndmp.launch.py plus the sim bridge and the bottle detector."""
    namespace = LaunchConfiguration("namespace")
    params_file = LaunchConfiguration("params_file")
    share = FindPackageShare("pndmp")
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="pndmp",
                              description="namespace of the nodes and their topics"),
        DeclareLaunchArgument("data_dir", default_value="~/.ros/pndmp",
                              description="folder of the demonstration store and the model"),
        DeclareLaunchArgument(
            "params_file", default_value=PathJoinSubstitution([share, "config", "pndmp.yaml"]),
            description="parameters file of the nodes"),
        DeclareLaunchArgument("retrain_on_negative", default_value="false",
                              description="retrain after every new negative"),
        DeclareLaunchArgument("camera_rate", default_value="2.0",
                              description="camera frames per second"),
        DeclareLaunchArgument("rviz", default_value="false",
                              description="start rviz2 with config/pndmp.rviz"),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution([share, "launch",
                                                                "pndmp.launch.py"])),
            launch_arguments={
                "namespace": namespace,
                "data_dir": LaunchConfiguration("data_dir"),
                "params_file": params_file,
                "retrain_on_negative": LaunchConfiguration("retrain_on_negative"),
                "robot": "none",        # this launch plays execute Paths itself
            }.items()),
        Node(package="pndmp", executable="sim_bridge", name="sim_bridge",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file,
                         {"auto_mark_collisions": True,
                          "camera_rate": ParameterValue(LaunchConfiguration("camera_rate"),
                                                        value_type=float)}]),
        Node(package="pndmp", executable="bottle_detector", name="bottle_detector",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file]),
        # the display topics in pndmp.rviz are relative: rviz2 in the namespace shows its robot
        Node(package="rviz2", executable="rviz2", name="rviz2", namespace=namespace,
             arguments=["-d", PathJoinSubstitution([share, "config", "pndmp.rviz"])],
             output="screen", condition=IfCondition(LaunchConfiguration("rviz"))),
    ])
