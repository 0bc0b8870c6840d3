"""Fixtures for the simulation-bridge tests: scenes are cheap (~0.3 s) but not free."""
import pytest


@pytest.fixture(scope="module")
def scene():
    from pndmp_sim_bridge import GraspScene
    s = GraspScene(seed=0)
    yield s
    s.close()
