"""Launch the trajectory server and the demonstration collector, and the arm's executor.

Arguments: ``namespace`` (default ``pndmp``), ``data_dir`` (store and model, default
``~/.ros/pndmp``), ``params_file`` (default the package's ``config/pndmp.yaml``),
``retrain_on_negative`` (default false), and ``robot``:

- ``real`` (default): also ``arm_executor``, with the real arm's topics remapped:
  ``joint_trajectory`` onto ``/<controller>/joint_trajectory`` (ros2_control's
  joint_trajectory_controller, argument ``controller``, default ``panda_arm_controller``),
  ``joint_states`` onto ``joint_states_topic`` (default ``/joint_states``, the
  joint_state_broadcaster's) and ``robot_description`` onto ``robot_description_topic``
  (default ``/robot_description``, robot_state_publisher's), for the executor and for the
  collector's ``record_demonstration``;
- ``sim``: ``arm_executor`` and the PyBullet ``sim_bridge`` answering the same interfaces in
  the namespace (``execute_paths`` false: plans reach it only as joint trajectories;
  ``auto_mark_collisions`` true);
- ``none``: the server and the collector only (what ``sim.launch.py`` includes).

    ros2 launch pndmp pndmp.launch.py robot:=real controller:=fr3_arm_controller
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, LaunchConfigurationEquals
from launch.substitutions import (LaunchConfiguration, PathJoinSubstitution,
                                  PythonExpression)
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    """Server + collector in one namespace, sharing one data folder, and the arm's side."""
    namespace = LaunchConfiguration("namespace")
    data_dir = LaunchConfiguration("data_dir")
    params_file = LaunchConfiguration("params_file")
    model_path = PathJoinSubstitution([data_dir, "model.json"])
    robot = LaunchConfiguration("robot")
    real = LaunchConfigurationEquals("robot", "real")
    not_real = IfCondition(PythonExpression(["'", robot, "' != 'real'"]))
    arm_topics = [("joint_states", LaunchConfiguration("joint_states_topic")),
                  ("robot_description", LaunchConfiguration("robot_description_topic"))]
    collector_parameters = [params_file,
                            {"data_dir": ParameterValue(data_dir, value_type=str),
                             "model_path": ParameterValue(model_path, value_type=str),
                             "retrain_on_negative": ParameterValue(
                                 LaunchConfiguration("retrain_on_negative"),
                                 value_type=bool)}]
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
        DeclareLaunchArgument("robot", default_value="real",
                              choices=["real", "sim", "none"],
                              description="real: the arm_executor on the real arm's topics; "
                                          "sim: the arm_executor and the sim bridge; none: "
                                          "server and collector only"),
        DeclareLaunchArgument("controller", default_value="panda_arm_controller",
                              description="the joint_trajectory_controller (robot:=real)"),
        DeclareLaunchArgument("joint_states_topic", default_value="/joint_states",
                              description="the arm's joint states (robot:=real)"),
        DeclareLaunchArgument("robot_description_topic", default_value="/robot_description",
                              description="the arm's URDF, latched (robot:=real)"),
        Node(package="pndmp", executable="trajectory_server", name="trajectory_server",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file,
                         {"model_path": ParameterValue(model_path, value_type=str)}]),
        # the collector: on a real arm it records the arm's own joint_states
        Node(package="pndmp", executable="demo_collector", name="demo_collector",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=collector_parameters, remappings=arm_topics, condition=real),
        Node(package="pndmp", executable="demo_collector", name="demo_collector",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=collector_parameters, condition=not_real),
        Node(package="pndmp", executable="arm_executor", name="arm_executor",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file], condition=real,
             remappings=arm_topics + [("joint_trajectory", PathJoinSubstitution(
                 ["/", LaunchConfiguration("controller"), "joint_trajectory"]))]),
        Node(package="pndmp", executable="arm_executor", name="arm_executor",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file], condition=LaunchConfigurationEquals("robot", "sim")),
        Node(package="pndmp", executable="sim_bridge", name="sim_bridge",
             namespace=namespace, output="screen", emulate_tty=True,
             parameters=[params_file, {"execute_paths": False, "auto_mark_collisions": True}],
             condition=LaunchConfigurationEquals("robot", "sim")),
    ])
