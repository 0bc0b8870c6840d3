"""ROS 2 node ``sim_bridge``: the PyBullet Panda with the grid box, the bottle and a camera.

A thin shell over :class:`pndmp_ros._logic.SimBridgeNodeCore` and
:class:`pndmp_sim_bridge.SimBridgeCore`: ``execute`` paths are played back, the rollout is
published on ``rollouts``, ``rollout_collided`` and ``rollout_contacts`` (and
``mark_negative`` on a collision when ``auto_mark_collisions`` is true); the camera and
``joint_states`` (relative to the namespace: one per robot) are published at
``camera_rate``. ``obstacles`` places unmodelled static boxes in the scene, at start and
whenever the parameter is set (``ros2 param set /pndmp/sim_bridge obstacles "0.03 0.02 0.1
0.4 0.1 0.3"``). PyBullet is not thread-safe, so every callback is in one callback group and
the node spins a single-threaded executor (parameter changes included).

Run: ``ros2 run pndmp sim_bridge``.
"""
import sys

from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import SingleThreadedExecutor

from ._logic import SimBridgeNodeCore
from ._logic.sim_bridge import parse_obstacles
from ._node import CoreNode, spin_node

__all__ = ["SimBridge", "main"]


class SimBridge(CoreNode):
    """Plays paths on the simulated Panda and renders its overhead camera."""

    def __init__(self, **kwargs):
        super().__init__("sim_bridge", **kwargs)
        p = self.declare_node_parameters("sim_bridge")
        from pndmp_sim_bridge import GraspScene, SimBridgeCore

        cell = None if p["bottle_cell"] < 0 else p["bottle_cell"]
        self.scene = GraspScene(seed=p["seed"], bottle_cell=cell,
                                obstacles=parse_obstacles(p["obstacles"]))
        self.bridge = SimBridgeCore(self.scene)
        self.core = SimBridgeNodeCore(
            self.bridge, self.factory, publish=self.publish, frame_id=p["frame_id"],
            camera_frame=p["camera_frame"], max_poses=p["max_poses"],
            auto_mark_collisions=p["auto_mark_collisions"], mode=p["mode"],
            execute_paths=p["execute_paths"],
            log=self.get_logger())
        self.wire("sim_bridge", self.core, p)
        self.core.publish_robot_description()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        position, yaw = self.scene.bottle_state()
        self.get_logger().info(
            f"ready: bottle at ({position[0]:.3f}, {position[1]:.3f}, {position[2]:.3f}) m, "
            f"yaw {yaw:.3f} rad; camera at {p['camera_rate']:g} Hz; auto_mark_collisions "
            f"{p['auto_mark_collisions']}")

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == "obstacles":
                try:
                    parse_obstacles(parameter.value)
                except ValueError as exc:
                    self.get_logger().warning(f"parameter refused: {exc}")
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, parameters):
        for parameter in parameters:
            if parameter.name == "obstacles":
                boxes = parse_obstacles(parameter.value)
                self.scene.set_obstacles(boxes)
                self.get_logger().info(f"obstacles: {len(boxes)} box(es): "
                                       f"{parameter.value or 'none'}")

    def destroy_node(self):
        """Disconnect PyBullet, then destroy the node."""
        self.scene.close()
        return super().destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run pndmp sim_bridge``."""
    return spin_node(SimBridge, SingleThreadedExecutor, args)


if __name__ == "__main__":
    sys.exit(main())
