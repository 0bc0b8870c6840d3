"""ROS 2 node ``demo_collector``: demonstrations in, labels, negatives, ``retrain``.

A thin shell over :class:`pndmp_ros._logic.DemoCollectorCore` and a
:class:`pndmp_ros.store.DemoStore` under ``data_dir``: every demonstration and label is
committed before its callback returns or its service answers. ``retrain`` runs on the
core's worker thread while the other callbacks keep being served (the retrain service has its
own callback group on a multi-threaded executor and only waits); the model is saved
atomically and published on ``model`` (reliable + transient local). The stored demonstrations
are published on ``demonstrations_markers`` (visualization_msgs/MarkerArray, transient local)
at start and on every change. On the way out the retrain worker is stopped and the store is
closed (its WAL checkpointed into ``pndmp.db``). ``record_demonstration`` (std_srvs/SetBool)
records the tip's poses from ``joint_states`` with the kinematics of ``robot_description`` (or
``urdf_file``) and stores them as a demonstration when it stops.

Run: ``ros2 run pndmp demo_collector``.
"""
import os
import sys
from functools import partial

from rclpy.executors import MultiThreadedExecutor

from pndmp_ros.parameters import collector_model_params, target_settings
from pndmp_ros.store import DemoStore

from ._logic import DemoCollectorCore
from .arm_executor import joint_name_list
from ._node import CoreNode, spin_node

__all__ = ["DemoCollector", "main"]


class DemoCollector(CoreNode):
    """Stores demonstrations and rollouts and trains PNDMP from them."""

    def __init__(self, **kwargs):
        super().__init__("demo_collector", **kwargs)
        p = self.declare_node_parameters("demo_collector")
        data_dir = os.path.expanduser(p["data_dir"])
        model_path = os.path.expanduser(p["model_path"] or os.path.join(data_dir, "model.json"))
        self.store = DemoStore.open_dir(data_dir)
        self.core = DemoCollectorCore(
            self.store, model_path=model_path, factory=self.factory, publish=self.publish,
            frame_id=p["frame_id"], max_poses=p["max_poses"],
            retrain_on_negative=p["retrain_on_negative"],
            model_params=collector_model_params(p),
            negative_push=p["negative_push"], negative_window=p["negative_window"],
            negative_mode=p["negative_mode"], settings=target_settings(p),
            mark_timeout=p["mark_timeout"], min_extent=p["min_extent"],
            min_relative_extent=p["min_relative_extent"], log=self.get_logger())
        urdf = None
        if p["urdf_file"]:
            with open(os.path.expanduser(p["urdf_file"]), encoding="utf-8") as fh:
                urdf = fh.read()
        self.core.configure_recording(base_frame=p["base_frame"], tip_frame=p["tip_frame"],
                                      joint_names=joint_name_list(p["joint_names"]), urdf=urdf)
        self.wire("demo_collector", self.core, p)
        self.core.publish_markers()       # what the store holds already, for a late RViz
        counts = self.store.counts()
        self.get_logger().info(
            f"ready: store {self.store.path} holds {counts['total']} demonstrations "
            f"({counts['positive']} positive, {counts['negative']} negative); model "
            f"{model_path}")

    def destroy_node(self):
        """Stop the retrain worker and close the store (WAL checkpoint), then destroy the node."""
        self.core.shutdown(wait=True)
        self.store.close()
        self.get_logger().info(f"store {self.store.path} closed")
        return super().destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run pndmp demo_collector``."""
    return spin_node(DemoCollector, partial(MultiThreadedExecutor, num_threads=3), args)


if __name__ == "__main__":
    sys.exit(main())
