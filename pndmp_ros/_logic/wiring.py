"""Which endpoints each node has, of which type and QoS, handled by which core method.

The rclpy nodes create exactly these endpoints (``pndmp_ros._node.CoreNode``), and the
in-process tests route messages by exactly this table, so the two cannot drift apart.

Every name is relative to the node's namespace (``/pndmp`` by default), ``joint_states``
included (as ros2_control publishes one per robot), so two robots can share a ROS domain.
``qos`` names a profile of :mod:`pndmp_ros.qos`: ``PATH`` (reliable, keep last 10),
``MODEL`` (reliable, transient local, keep last 1), ``LATCHED`` (the same, for the RViz
topics), ``EVENT`` (reliable, keep last 10), ``SENSOR`` (``qos_profile_sensor_data``).
``group`` names a callback group of the node: endpoints in one group never run concurrently;
different groups may (MultiThreadedExecutor).
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Endpoint", "Timer", "ENDPOINTS", "TIMERS", "endpoints_of"]


@dataclass(frozen=True)
class Endpoint:
    """A publisher (``pub``), subscription (``sub``) or service server (``srv``)."""

    kind: str
    name: str
    type: str
    qos: str = ""
    handler: str = ""
    group: str = "main"
    description: str = ""
    on_matched: str = ""        # pub: core method called when a subscriber joins


@dataclass(frozen=True)
class Timer:
    """A periodic callback whose rate (Hz) is the parameter ``rate_parameter``."""

    name: str
    rate_parameter: str
    handler: str
    group: str = "main"


ENDPOINTS = {
    "trajectory_server": (
        Endpoint("srv", "plan", "nav_msgs/srv/GetPlan", handler="handle_plan", group="plan",
                 description="plan a Path from request.start to request.goal"),
        Endpoint("sub", "model", "std_msgs/msg/String", "MODEL", "on_model", group="model",
                 description="PNDMP model (JSON); swapped atomically"),
        Endpoint("sub", "constraints", "std_msgs/msg/String", "MODEL", "on_constraints",
                 group="model",
                 description="the collector's stored contacts (JSON), for the guarded plans"),
        Endpoint("pub", "planned_path", "nav_msgs/msg/Path", "LATCHED",
                 on_matched="on_planned_path_matched",
                 description="every plan served, for RViz (published after the answer, "
                             "while subscribed)"),
    ),
    "demo_collector": (
        Endpoint("sub", "demonstrations", "nav_msgs/msg/Path", "PATH", "on_demonstration",
                 description="one message = one demonstration, stored before acknowledged"),
        Endpoint("srv", "label_demonstration", "std_srvs/srv/SetBool", handler="handle_label",
                 description="label the most recent unlabelled demonstration "
                             "(true = positive)"),
        Endpoint("sub", "execute", "nav_msgs/msg/Path", "PATH", "on_execute",
                 description="plans sent for execution (to extend a rollout cut short)"),
        Endpoint("sub", "rollouts", "nav_msgs/msg/Path", "PATH", "on_rollout",
                 description="executed rollouts"),
        Endpoint("sub", "rollout_contacts", "nav_msgs/msg/Path", "PATH",
                 "on_rollout_contacts",
                 description="contacts of the rollout with the same stamp"),
        Endpoint("sub", "mark_negative", "std_msgs/msg/Empty", "EVENT", "on_mark_negative",
                 description="mark the most recent rollout as a negative demonstration"),
        Endpoint("srv", "record_demonstration", "std_srvs/srv/SetBool",
                 handler="handle_record", group="record",
                 description="true starts recording the tip's poses from joint_states, false "
                             "stops and stores them as a demonstration"),
        Endpoint("sub", "joint_states", "sensor_msgs/msg/JointState", "SENSOR",
                 "on_joint_state", group="record",
                 description="the arm's joint states, sampled while recording"),
        Endpoint("sub", "robot_description", "std_msgs/msg/String", "MODEL",
                 "on_robot_description", group="record",
                 description="the arm's URDF (robot_state_publisher's, latched), for "
                             "recording"),
        Endpoint("srv", "retrain", "std_srvs/srv/Trigger", handler="handle_retrain",
                 group="retrain",
                 description="PNEM on all labelled data, warm-started; publishes model"),
        Endpoint("pub", "model", "std_msgs/msg/String", "MODEL",
                 description="the trained model (JSON), latched"),
        Endpoint("pub", "constraints", "std_msgs/msg/String", "MODEL",
                 description="the negative rollouts' contacts (tip, normal, depth) and the "
                             "margin (JSON), latched, published with every model"),
        Endpoint("pub", "demonstrations_markers", "visualization_msgs/msg/MarkerArray",
                 "LATCHED",
                 description="the stored demonstrations for RViz, republished on every "
                             "change"),
    ),
    "sim_bridge": (
        Endpoint("sub", "execute", "nav_msgs/msg/Path", "PATH", "on_execute",
                 description="a path to play back on the simulated Panda"),
        Endpoint("pub", "rollouts", "nav_msgs/msg/Path", "PATH",
                 description="the executed end-effector path"),
        Endpoint("pub", "rollout_collided", "std_msgs/msg/Bool", "PATH",
                 description="whether the rollout collided"),
        Endpoint("pub", "rollout_contacts", "nav_msgs/msg/Path", "PATH",
                 description="contact points and normals (x axis; roll carries depth)"),
        Endpoint("pub", "mark_negative", "std_msgs/msg/Empty", "EVENT",
                 description="published on a collision when auto_mark_collisions is true"),
        Endpoint("pub", "joint_states", "sensor_msgs/msg/JointState", "SENSOR",
                 description="Panda joint positions and velocities, at joint_state_rate"),
        Endpoint("sub", "joint_trajectory", "trajectory_msgs/msg/JointTrajectory", "PATH",
                 "on_joint_trajectory",
                 description="a joint trajectory to play in real time, as a "
                             "joint_trajectory_controller would"),
        Endpoint("pub", "robot_description", "std_msgs/msg/String", "MODEL",
                 description="the arm's URDF, latched (as robot_state_publisher)"),
        Endpoint("pub", "camera/image_raw", "sensor_msgs/msg/Image", "SENSOR",
                 description="overhead camera, rgb8"),
        Endpoint("pub", "camera/depth", "sensor_msgs/msg/Image", "SENSOR",
                 description="overhead camera depth, 32FC1, metres"),
        Endpoint("pub", "camera/camera_info", "sensor_msgs/msg/CameraInfo", "SENSOR",
                 description="overhead camera intrinsics"),
    ),
    "arm_executor": (
        Endpoint("sub", "execute", "nav_msgs/msg/Path", "PATH", "on_execute",
                 description="a plan to execute on the arm (IK from the current joint state)"),
        Endpoint("sub", "joint_states", "sensor_msgs/msg/JointState", "SENSOR",
                 "on_joint_state",
                 description="the arm's joint states (the current state; the rollout)"),
        Endpoint("sub", "robot_description", "std_msgs/msg/String", "MODEL",
                 "on_robot_description",
                 description="the arm's URDF (robot_state_publisher's, latched)"),
        Endpoint("pub", "joint_trajectory", "trajectory_msgs/msg/JointTrajectory", "PATH",
                 description="the plan as joint positions and velocities, for a "
                             "joint_trajectory_controller (remap to "
                             "/<controller>/joint_trajectory)"),
        Endpoint("pub", "rollouts", "nav_msgs/msg/Path", "PATH",
                 description="the executed tip path, recorded from joint_states, with the "
                             "execute stamp"),
    ),
    "bottle_detector": (
        Endpoint("sub", "camera/image_raw", "sensor_msgs/msg/Image", "SENSOR", "on_image"),
        Endpoint("sub", "camera/depth", "sensor_msgs/msg/Image", "SENSOR", "on_depth"),
        Endpoint("sub", "camera/camera_info", "sensor_msgs/msg/CameraInfo", "SENSOR",
                 "on_camera_info"),
        Endpoint("pub", "bottle_pose", "geometry_msgs/msg/PoseStamped", "PATH",
                 description="bottle position and yaw (cap to sticker), world frame"),
    ),
}

TIMERS = {
    "trajectory_server": (),
    "demo_collector": (),
    "sim_bridge": (
        Timer("camera", "camera_rate", "on_camera_timer"),
        Timer("joint_states", "joint_state_rate", "on_joint_state_timer"),
    ),
    "arm_executor": (
        Timer("rollout", "rollout_check_rate", "on_timer"),
    ),
    "bottle_detector": (),
}


def endpoints_of(node, kind=None):
    """Return the endpoints of ``node``, optionally of one ``kind``."""
    return tuple(e for e in ENDPOINTS[node] if kind is None or e.kind == kind)
