"""The ``plan`` service benchmark: round trip over loopback DDS against the rclpy floor.

Run:  python3 bench/ros_plan.py  [--n 500] [--n-points 0] [--duration 0]

The code is :mod:`pndmp_ros.plan_benchmark` (rclpy is imported only inside ``pndmp_ros``); see
its docstring for what is measured. Without rclpy it prints the poses-per-plan table, says why
the ROS part is skipped and exits 0.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from pndmp_ros.plan_benchmark import build_parser, main  # noqa: E402

__all__ = ["build_parser", "main"]

if __name__ == "__main__":
    sys.exit(main())
