"""Fixtures: the real ROS 2 Jazzy message definitions (rosbags typestore) as a factory."""
import pytest
from ros_helpers import make_typestore

from pndmp_ros.conversions import MessageFactory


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
