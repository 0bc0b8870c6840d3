"""The behaviour of the four nodes, as plain Python classes that import no rclpy.

Each ``pndmp_ros/<node>.py`` is a thin rclpy shell: it declares the parameters, creates the
endpoints listed for it in :mod:`pndmp_ros._logic.wiring` with the QoS named there, and
delegates every callback to the class here, which reads and builds messages through a
:class:`pndmp_ros.conversions.MessageFactory`. The same classes, wired by the same table, run
in-process in the tests with the Jazzy message classes of ``rosbags``.
"""
from .bottle_detector import BottleDetectorCore
from .demo_collector import DemoCollectorCore, Reply
from .sim_bridge import SimBridgeNodeCore
from .trajectory_server import PlanResult, TrajectoryServerCore
from ..validation import BadInput, check_path
from .wiring import ENDPOINTS, Endpoint, Timer, TIMERS

__all__ = [
    "BadInput", "BottleDetectorCore", "DemoCollectorCore", "ENDPOINTS", "Endpoint",
    "PlanResult", "Reply", "SimBridgeNodeCore", "TIMERS", "Timer", "TrajectoryServerCore",
    "check_path",
]
