"""The real ROS 2 Jazzy message definitions, from the rosbags typestore, as a factory.

rosbags ships the Jazzy *message* types; the three services we use (nav_msgs/GetPlan,
std_srvs/SetBool, std_srvs/Trigger) are registered here from their .srv text (copied from
ros2/common_interfaces, jazzy branch).
"""
import functools

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from pndmp_ros.conversions import MessageFactory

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


@pytest.fixture(scope="session")
def jazzy():
    """``(typestore, factory)`` for the Jazzy message definitions."""
    store, aliases = make_typestore()
    return store, MessageFactory.from_typestore(store, aliases)


@pytest.fixture(scope="session")
def factory(jazzy):
    return jazzy[1]


@pytest.fixture(scope="session")
def typestore(jazzy):
    return jazzy[0]


def cdr_round_trip(typestore, msg):
    """Serialise to CDR and back with the message's own Jazzy type."""
    data = typestore.serialize_cdr(msg, msg.__msgtype__)
    return typestore.deserialize_cdr(data, msg.__msgtype__)
