"""Shared helpers of the ROS-logic tests: Jazzy types, demonstrations, an in-process bus.

rosbags ships the Jazzy *message* types; the three services we use (nav_msgs/GetPlan,
std_srvs/SetBool, std_srvs/Trigger) are registered here from their .srv text (copied from
ros2/common_interfaces, jazzy branch).
"""
import functools

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pndmp_ros import conversions as cv
from pndmp_ros._logic.wiring import ENDPOINTS

SERVICES = {
    "nav_msgs/srv/GetPlan": ("geometry_msgs/PoseStamped start\n"
                             "geometry_msgs/PoseStamped goal\nfloat32 tolerance",
                             "nav_msgs/Path plan"),
    "std_srvs/srv/SetBool": ("bool data", "bool success\nstring message"),
    "std_srvs/srv/Trigger": ("", "bool success\nstring message"),
}


@functools.lru_cache(maxsize=None)
def make_typestore():
    """Jazzy typestore with the service request/response types registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    aliases = {}
    for name, (request, response) in SERVICES.items():
        for part, text in (("Request", request), ("Response", response)):
            types = get_types_from_msg(text, f"{name}_{part}")
            store.register(types)
            (registered,) = types.keys()
            aliases[f"{name}_{part}"] = registered
    return store, dict(aliases)


def cdr_round_trip(typestore, msg):
    """Serialise to CDR and back with the message's own Jazzy type."""
    data = typestore.serialize_cdr(msg, msg.__msgtype__)
    return typestore.deserialize_cdr(data, msg.__msgtype__)


START = np.array([0.4, -0.2, 0.3])
GOAL = np.array([0.5, 0.2, 0.2])


def demo(k=0, n=100, duration=2.0, start=START, goal=GOAL, bump=0.1):
    """A minimum-jerk reach with a bump in z: (times (n,), positions (n, 3))."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    p = start + (goal - start) * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    p[:, 2] += bump * np.sin(np.pi * s) + 0.004 * k
    p[:, 0] += 0.003 * k * np.sin(2 * np.pi * s)
    return t, p


def path_msg(factory, times, positions, *, frame_id="world", stamp=100.0):
    return cv.arrays_to_path(factory, times, positions, frame_id=frame_id, stamp=stamp)


def plan_request(factory, start, goal, *, frame_id="", goal_q=(0.0, 0.0, 0.0, 1.0)):
    return factory.make(
        "nav_msgs/srv/GetPlan_Request",
        start=cv.pose_stamped(factory, start, frame_id=frame_id, stamp=0.0),
        goal=cv.pose_stamped(factory, goal, goal_q, frame_id=frame_id, stamp=0.0),
        tolerance=0.0)


class Bus:
    """Routes messages between cores in-process, by the node wiring table.

    Every published message is serialised to CDR and back with its Jazzy type before it
    is delivered, as it would be on the wire.
    """

    def __init__(self, typestore, namespace="/pndmp"):
        self.typestore = typestore
        self.ns = namespace
        self.subscribers = {}     # full topic name -> [callable]
        self.services = {}        # full service name -> callable(request)
        self.log = []             # (topic, msg) as published
        self.now = 1000.0

    def full(self, name):
        return name if name.startswith("/") else f"{self.ns}/{name}"

    def attach(self, node, core):
        for e in ENDPOINTS[node]:
            if e.kind == "sub":
                self.subscribers.setdefault(self.full(e.name), []).append(
                    getattr(core, e.handler))
            elif e.kind == "srv":
                handler = getattr(core, e.handler)
                if e.handler == "handle_plan":
                    self.services[self.full(e.name)] = (
                        lambda req, h=handler: h(req, self.now))
                else:
                    self.services[self.full(e.name)] = handler

    def publisher(self, node):
        names = {e.name for e in ENDPOINTS[node] if e.kind == "pub"}

        def publish(name, msg):
            assert name in names, f"{node} has no publisher {name!r}"
            self.deliver(self.full(name), msg)

        return publish

    def deliver(self, topic, msg):
        wire = self.typestore.serialize_cdr(msg, msg.__msgtype__)
        self.log.append((topic, msg))
        for callback in self.subscribers.get(topic, []):
            callback(self.typestore.deserialize_cdr(wire, msg.__msgtype__))

    def call(self, name, request):
        return self.services[self.full(name)](request)

    def messages(self, topic):
        return [m for t, m in self.log if t == self.full(topic)]
