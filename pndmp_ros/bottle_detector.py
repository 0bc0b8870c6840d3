"""ROS 2 node ``bottle_detector``: camera image, depth and info in, ``bottle_pose`` out.

A thin shell over :class:`pndmp_ros._logic.BottleDetectorCore` and
:class:`pndmp_perception.BottleDetector`; the camera's pose in the world is the
parameter ``camera_pose`` (row-major 4 x 4).

Run: ``ros2 run pndmp bottle_detector``.
"""
import sys

from rclpy.executors import SingleThreadedExecutor

from ._logic import BottleDetectorCore
from ._node import CoreNode, spin_node

__all__ = ["BottleDetectorNode", "main"]


class BottleDetectorNode(CoreNode):
    """Detects the bottle in the overhead camera's frames."""

    def __init__(self, **kwargs):
        super().__init__("bottle_detector", **kwargs)
        p = self.declare_node_parameters("bottle_detector")
        from pndmp_perception import BottleDetector

        self.core = BottleDetectorCore(
            BottleDetector(), self.factory, publish=self.publish,
            world_from_camera=list(p["camera_pose"]), world_frame=p["world_frame"],
            max_skew=p["max_skew"], log=self.get_logger())
        self.wire("bottle_detector", self.core, p)
        self.get_logger().info("ready: waiting for camera frames")


def main(args=None) -> int:
    """Entry point of ``ros2 run pndmp bottle_detector``."""
    return spin_node(BottleDetectorNode, SingleThreadedExecutor, args)


if __name__ == "__main__":
    sys.exit(main())
