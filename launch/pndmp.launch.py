"""Launch the trajectory server and the demonstration collector (for a real robot).

Arguments: ``namespace`` (default ``pndmp``), ``data_dir`` (store and model, default
``~/.ros/pndmp``), ``params_file`` (default the package's ``config/pndmp.yaml``),
``retrain_on_negative`` (default false).

    ros2 launch pndmp pndmp.launch.py data_dir:=/tmp/pndmp
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    """Server + collector in one namespace, sharing one data folder."""
    namespace = LaunchConfiguration("namespace")
    data_dir = LaunchConfiguration("data_dir")
    params_file = LaunchConfiguration("params_file")
    model_path = PathJoinSubstitution([data_dir, "model.json"])
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="pndmp",
                              description="namespace of the nodes and their topics"),
        DeclareLaunchArgument("data_dir", default_value="~/.ros/pndmp",
                              description="folder of the demonstration store and the model"),
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([FindPackageShare("pndmp"), "config",
                                                "pndmp.yaml"]),
            description="parameters file of the nodes"),
        DeclareLaunchArgument("retrain_on_negative", default_value="false",
                              description="retrain after every new negative"),
        Node(package="pndmp", executable="trajectory_server", name="trajectory_server",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file,
                         {"model_path": ParameterValue(model_path, value_type=str)}]),
        Node(package="pndmp", executable="demo_collector", name="demo_collector",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file,
                         {"data_dir": ParameterValue(data_dir, value_type=str),
                          "model_path": ParameterValue(model_path, value_type=str),
                          "retrain_on_negative": ParameterValue(
                              LaunchConfiguration("retrain_on_negative"), value_type=bool)}]),
    ])
