"""ament_flake8 over the ROS side of the package (skipped where ament is not installed).

The configuration (test/ros/ament_flake8.ini) is ament's with the project's conventions where
they differ (double quotes, numpydoc, 99 columns, isort imports); ``make test`` also runs
plain flake8 (PyPI) over the whole package with setup.cfg.
"""
import os

import pytest

main_with_errors = pytest.importorskip(
    "ament_flake8.main", reason="ament_flake8 is not installed (source a ROS 2 Jazzy setup)"
).main_with_errors

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
CONFIG = os.path.join(os.path.dirname(__file__), "ament_flake8.ini")


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        rc, errors = main_with_errors(argv=["--config", CONFIG, "pndmp_ros", "launch",
                                            "test/ros"])
    finally:
        os.chdir(cwd)
    assert rc == 0, \
        "Found %d code style errors / warnings:\n" % len(errors) + "\n".join(errors)
