"""ament_pep257 over the ROS side of the package (skipped where ament is not installed).

The project writes numpydoc docstrings, so the numpy convention is checked (with ament's
exemption of missing docstrings, D100-D107).
"""
import os

import pytest

main = pytest.importorskip(
    "ament_pep257.main", reason="ament_pep257 is not installed (source a ROS 2 Jazzy setup)"
).main

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    paths = [os.path.join(ROOT, p) for p in ("pndmp_ros", "launch", "test/ros")]
    rc = main(argv=["--convention", "numpy", "--add-ignore", "D100", "D101", "D102", "D103",
                    "D104", "D105", "D106", "D107", "--"] + paths)
    assert rc == 0, "Found code style errors / warnings"
