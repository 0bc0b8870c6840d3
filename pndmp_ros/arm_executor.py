"""ROS 2 node ``arm_executor``: ``execute`` Paths in, joint trajectories out, rollouts back.

A thin shell over :class:`pndmp_ros._logic.arm.ArmExecutorCore`: the arm's kinematics come from
``robot_description`` (std_msgs/String, latched by robot_state_publisher; or the file
``urdf_file``), the current state from ``joint_states``; every ``execute`` Path is solved by IK
from that state and sent on ``joint_trajectory`` (remap it onto
``/<controller>/joint_trajectory``); the executed tip path, recorded from ``joint_states``, is
published on ``rollouts`` with the ``execute`` stamp. One callback group: the IK and the
recording never overlap.

Run: ``ros2 run pndmp arm_executor --ros-args -r
joint_trajectory:=/panda_arm_controller/joint_trajectory``.
"""
import sys

from rclpy.executors import SingleThreadedExecutor

from ._logic.arm import ArmExecutorCore
from ._node import CoreNode, spin_node

__all__ = ["ArmExecutor", "main"]


def joint_name_list(text):
    """Parse a ``joint_names`` parameter: names separated by spaces or commas ([] if empty)."""
    return [n for n in str(text).replace(",", " ").split() if n]


class ArmExecutor(CoreNode):
    """Sends plans to a ros2_control joint trajectory controller and records the rollouts."""

    def __init__(self, **kwargs):
        super().__init__("arm_executor", **kwargs)
        p = self.declare_node_parameters("arm_executor")
        self.core = ArmExecutorCore(
            self.factory, publish=self.publish, frame_id=p["frame_id"],
            base_frame=p["base_frame"], tip_frame=p["tip_frame"],
            joint_names=joint_name_list(p["joint_names"]), settle_time=p["settle_time"],
            max_poses=p["max_poses"], log=self.get_logger())
        if p["urdf_file"]:
            with open(p["urdf_file"], encoding="utf-8") as fh:
                self.core.set_robot_description(fh.read())
        self.wire("arm_executor", self.core, p)
        source = p["urdf_file"] or "the robot_description topic"
        self.get_logger().info(f"ready: kinematics from {source}, tip {p['tip_frame']!r} in "
                               f"{p['base_frame']!r}")


def main(args=None) -> int:
    """Entry point of ``ros2 run pndmp arm_executor``."""
    return spin_node(ArmExecutor, SingleThreadedExecutor, args)


if __name__ == "__main__":
    sys.exit(main())
