"""ROS 2 node ``trajectory_server``: the ``plan`` service (nav_msgs/srv/GetPlan).

A thin shell over :class:`pndmp_ros._logic.TrajectoryServerCore`: it declares the parameters,
loads ``model_path`` if present, subscribes ``model`` (std_msgs/String, JSON, reliable +
transient local) and swaps the model atomically, publishes every plan it serves on
``planned_path`` (nav_msgs/Path, reliable + transient local, depth 1, for RViz; only while it
has a subscriber, and the newest plan again when one joins, from the matched event), and lets
``negative_weight`` change at run time (screened in the on-set callback, applied in the
post-set callback).

Run: ``ros2 run pndmp trajectory_server``.
"""
import sys

from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import SingleThreadedExecutor

from ._logic import TrajectoryServerCore
from ._node import CoreNode, spin_node

__all__ = ["TrajectoryServer", "main"]


class TrajectoryServer(CoreNode):
    """Plans with the current PNDMP model."""

    def __init__(self, **kwargs):
        super().__init__("trajectory_server", **kwargs)
        p = self.declare_node_parameters("trajectory_server")
        self.core = TrajectoryServerCore(
            self.factory, frame_id=p["frame_id"], negative_weight=p["negative_weight"],
            duration=p["duration"], n_points=p["n_points"], log=self.get_logger(),
            plan_mode=p["plan_mode"], constraint_radius=p["constraint_radius"],
            publish=self.publish, subscriber_count=self.subscriber_count)
        self.core.load_model_file(p["model_path"])
        self.wire("trajectory_server", self.core, p)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.get_logger().info(
            f"ready: model {self.core.model_version or 'none yet'}, plan_mode "
            f"{self.core.plan_mode}, negative_weight {self.core.negative_weight:g}")

    def destroy_node(self):
        """Stop the ``planned_path`` thread, then destroy the node."""
        self.core.close()
        return super().destroy_node()

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == "negative_weight":
                reason = self.core.check_negative_weight(parameter.value)
                if reason is not None:
                    self.get_logger().warning(f"parameter refused: {reason}")
                    return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, parameters):
        for parameter in parameters:
            if parameter.name == "negative_weight":
                self.core.set_negative_weight(parameter.value)


def main(args=None) -> int:
    """Entry point of ``ros2 run pndmp trajectory_server``.

    A single-threaded executor: a plan takes about 3 ms, so the model subscription and the
    parameter services lose nothing by waiting for it, and a multi-threaded executor's
    threads contend for the GIL with the response's serialisation (measurements:
    docs/decisions/ros.md, "The plan service").
    """
    return spin_node(TrajectoryServer, SingleThreadedExecutor, args)


if __name__ == "__main__":
    sys.exit(main())
