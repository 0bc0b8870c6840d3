"""Fixtures of the kinematics tests: the Panda URDF that pybullet_data ships, the chain built
from it, and PyBullet as the independent reference (kin_helpers.PyBulletReference)."""
import os

import pytest
from kin_helpers import PyBulletReference

from pndmp_kinematics import KinematicChain


@pytest.fixture(scope="session")
def panda_urdf_path():
    pybullet_data = pytest.importorskip("pybullet_data")
    path = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
    if not os.path.exists(path):
        pytest.skip(f"pybullet_data has no Panda URDF at {path}")
    return path


@pytest.fixture(scope="session")
def panda_urdf(panda_urdf_path):
    with open(panda_urdf_path, encoding="utf-8") as fh:
        return fh.read()


@pytest.fixture(scope="session")
def panda(panda_urdf):
    """The sim bridge's chain: panda_link0 to panda_grasptarget."""
    return KinematicChain.from_urdf(panda_urdf, "panda_link0", "panda_grasptarget")


@pytest.fixture(scope="module")
def pybullet_panda(panda_urdf_path):
    pytest.importorskip("pybullet")
    ref = PyBulletReference(panda_urdf_path)
    yield ref
    ref.close()
