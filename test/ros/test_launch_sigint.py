"""Ctrl-C on ``ros2 launch pndmp sim.launch.py``: every node exits 0, no traceback, store closed.

SIGINT to the launch's process group (what a terminal sends on Ctrl-C) reaches each node
twice: once from the terminal, once from launch. Three cases: SIGINT to the launch process
alone (each node gets one, from launch), to the group (each node gets two), and to the group
twice in a row (three or more). Skipped where rclpy or the ``ros2`` command is missing.
"""
import os
import re
import shutil
import tempfile

import pytest

pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")
pytest.importorskip("launch_ros", reason="launch_ros (ROS 2 Jazzy) is not installed")
if shutil.which("ros2") is None:
    pytest.skip("the ros2 command is not on PATH (source a ROS 2 Jazzy setup)",
                allow_module_level=True)

from launch_harness import NODES, Launch  # noqa: E402


@pytest.mark.parametrize("how", ["launch", "group", "group twice"])
def test_sigint_stops_every_node_cleanly(how):
    data_dir = tempfile.mkdtemp(prefix="pndmp_sigint_")
    launch = Launch("sim.launch.py", {"namespace": f"pndmp_sigint_{os.getpid()}",
                                      "data_dir": data_dir, "camera_rate": "5.0"})
    try:
        assert launch.wait_ready(), f"the nodes did not start:\n{launch.output}"
        if how == "launch":
            launch.interrupt_launch()
        else:
            launch.interrupt_group(times=2 if how == "group twice" else 1)
        rc = launch.wait(timeout=60)
    except BaseException:
        launch.kill()
        raise
    output = launch.output
    assert rc == 0, output
    assert launch.node_exits() == {node: "clean" for node in NODES}, output
    assert "Traceback" not in output, output
    assert "KeyboardInterrupt" not in output and "ExternalShutdownException" not in output
    # the collector closed its store: the WAL was checkpointed into pndmp.db
    assert re.search(r"\.demo_collector\]: store \S+pndmp\.db closed", output), output
    wal = os.path.join(data_dir, "pndmp.db-wal")
    assert not os.path.exists(wal) or os.path.getsize(wal) == 0
