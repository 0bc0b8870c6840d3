"""QoS profiles of the pndmp topics, each with the reason for its choice.

Imported by the node modules only (it needs rclpy). :mod:`pndmp_ros._logic.wiring` names a
profile of :data:`PROFILES` for every topic.
"""
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

__all__ = ["PATH_QOS", "MODEL_QOS", "LATCHED_QOS", "EVENT_QOS", "SENSOR_QOS", "PROFILES"]

#: Demonstrations, rollouts, plans sent to execute, contacts, the bottle pose: every message
#: is data that must not be dropped, and a short queue absorbs a burst while a callback is
#: busy. Volatile: a late subscriber must not receive old demonstrations twice.
PATH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)

#: The trained model: only the newest matters, and a trajectory server that starts (or
#: restarts) after the last retrain must still receive it, so the publisher keeps it for late
#: joiners (transient local, keep last 1).
MODEL_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: What RViz shows (``planned_path``, ``demonstrations_markers``): only the newest state
#: matters, and an RViz started later must still see it, so the publisher keeps the last one
#: for late joiners (reliable, transient local, keep last 1), as ``robot_description`` does.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: Operator events (mark_negative): reliable so that no mark is lost; volatile so that an old
#: mark is never replayed to a collector that starts later. Compatible with the default QoS of
#: ``ros2 topic pub``.
EVENT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)

#: Camera images, camera info and joint states: a stream where the newest frame is what
#: counts; best effort with a small queue, as for every ROS sensor driver.
SENSOR_QOS = qos_profile_sensor_data

PROFILES = {"PATH": PATH_QOS, "MODEL": MODEL_QOS, "LATCHED": LATCHED_QOS, "EVENT": EVENT_QOS,
            "SENSOR": SENSOR_QOS}
