"""Fixtures: the real ROS 2 Jazzy message definitions (rosbags typestore) as a factory, and
an empty demonstration store."""
import pytest
from ros_helpers import make_typestore

from pndmp_ros.conversions import MessageFactory
from pndmp_ros.store import DemoStore


@pytest.fixture
def store(tmp_path):
    """An empty :class:`DemoStore` in ``tmp_path / "data"``, closed after the test."""
    s = DemoStore.open_dir(tmp_path / "data")
    yield s
    s.close()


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


@pytest.fixture
def published():
    """A list that a core's ``publish(name, msg)`` callback appends ``(name, msg)`` to."""
    return []
