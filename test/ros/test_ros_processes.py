"""The nodes as processes over real DDS (loopback), started through their console scripts.

What a user does, with what the wheels provide (no ``ros2 launch`` needed):

- the whole loop, as ``pndmp demo ros`` runs it: four processes, demonstrations published and
  labelled, retrain, plan, execute on the sim bridge, whose rollout collides with an
  unmodelled pillar and sends ``mark_negative`` itself, retrain, plan again, until a rollout
  is collision-free; then SIGINT once to every node;
- two namespaces on one domain: what robot A learns never reaches robot B, and every topic
  of each is under its namespace; then SIGINT twice in a row to every node;
- ``kill -9`` of the collector right after it acknowledged a label loses nothing: the store
  holds it, and the restarted collector reports it.

Each node must exit 0 with no traceback. DDS is on loopback with this worker's own domain
(test/conftest.py). Under ``CI=true`` a missing rclpy fails this module instead of skipping.
"""
import re
import time

import pytest

pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from rclpy_helpers import reach_demo  # noqa: E402

from pndmp_ros._logic.wiring import ENDPOINTS  # noqa: E402
from pndmp_ros.ros_demo import ros_demo  # noqa: E402
from pndmp_ros.store import DemoStore  # noqa: E402
from pndmp_ros.system import NodeSystem, UserClient  # noqa: E402

MAX_CYCLES = 6      # the demo's default; the loop cleared in 2 here (docs/decisions/ros.md)


def _clean(outputs):
    for node, output in outputs.items():
        assert "Traceback" not in output, f"{node}:\n{output}"
        assert "KeyboardInterrupt" not in output, f"{node}:\n{output}"


def test_the_loop_over_dds_clears_the_unmodelled_pillar(tmp_path):
    result = ros_demo(tmp_path / "demo", namespace="loop", loopback=False,
                      max_cycles=MAX_CYCLES, stream=open(tmp_path / "transcript.txt", "w"))
    transcript = "\n".join(result["transcript"])
    cycles = result["cycles"]
    assert cycles[0]["collided"], transcript                  # the pillar is in the way
    assert 4.0 < cycles[0]["depth_mm"] < 16.0, transcript     # about the declared 8 mm
    assert result["cleared"], transcript
    for row in cycles[:-1]:                                   # every collision became a
        assert "+1 negatives" in row["retrain"] or "+2 negatives" in row["retrain"], row
    assert result["exit_codes"] == {"trajectory_server": 0, "demo_collector": 0,
                                    "sim_bridge": 0, "bottle_detector": 0}, transcript
    _clean({n: open(p).read() for n, p in result["outputs"].items()})
    assert (tmp_path / "demo" / "trajectories.png").stat().st_size > 10_000
    # the server guarded its own plans (plan_mode guarded, the default): once contacts are
    # stored, each plan is the line search's choice within the shape bound (or says what
    # widened it)
    server_log = open(result["outputs"]["trajectory_server"]).read()
    guarded = re.findall(r"guarded: \d+ contacts near, min slack (-?[\d.]+) mm, shape "
                         r"([\d.]+) mm of bound ([\d.]+) mm(, [a-z ]+)?\)", server_log)
    assert len(guarded) >= len(cycles) - 1, server_log
    for slack, shape, bound, limited in guarded:
        assert float(shape) <= float(bound) + 0.05, (shape, bound, limited)


def test_two_namespaces_do_not_see_each_other_and_a_double_sigint_is_clean(tmp_path):
    nodes = ("trajectory_server", "demo_collector")
    systems = {k: NodeSystem(f"robot_{k}", tmp_path / k, nodes=nodes) for k in "ab"}
    client = None
    try:
        for system in systems.values():
            system.wait_ready(timeout=60)
        client = UserClient("robot_a")
        for k in range(3):
            t, p = reach_demo(k)
            client.publish_demonstration(t, p, stamp=10.0 + k)
            assert client.label(True).success
        answer = client.retrain()
        assert answer.success, answer.message
        assert len(client.plan(reach_demo(0)[1][0], reach_demo(0)[1][-1]).positions) > 0 or \
            systems["a"].processes["trajectory_server"].wait_for("model 1 installed", 10)

        expected = {e.name for n in nodes for e in ENDPOINTS[n] if e.kind != "srv"}
        UserClient.wait(lambda: all(f"/robot_{k}/{name}" in client.topic_names()
                                    for k in "ab" for name in expected), 30,
                        "every topic of both namespaces")
        ours = {t for t in client.topic_names()
                if not t.startswith(("/rosout", "/parameter_events"))}
        assert all(t.startswith(("/robot_a/", "/robot_b/")) for t in ours), sorted(ours)
        time.sleep(1.0)                                   # room for anything to leak
        assert "model 1 installed" not in systems["b"].processes["trajectory_server"].output
    finally:
        if client is not None:
            client.close()
        codes = {k: s.stop(times=2) for k, s in systems.items()}
        for s in systems.values():
            s.kill()
    assert codes == {k: {n: 0 for n in nodes} for k in "ab"}, codes
    for k, system in systems.items():
        _clean(system.outputs())
    for k, count in (("a", 3), ("b", 0)):
        with DemoStore.open_dir(tmp_path / k) as store:
            assert store.counts()["total"] == count, k


def test_kill_9_of_the_collector_right_after_an_acknowledged_label_loses_nothing(tmp_path):
    system = NodeSystem("crash", tmp_path, nodes=("demo_collector",))
    client = None
    try:
        system.wait_ready(timeout=60)
        client = UserClient("crash")
        for k in range(2):
            t, p = reach_demo(k)
            client.publish_demonstration(t, p, stamp=10.0 + k)
            assert client.label(True).success
        system.processes["demo_collector"].kill()          # kill -9, no clean-up at all
        with DemoStore.open_dir(tmp_path) as store:
            counts = store.counts()
        assert counts["positive"] == 2 and counts["total"] == 2, counts
        restarted = system.start("demo_collector")
        assert restarted.wait_ready(timeout=60), restarted.output
        assert "holds 2 demonstrations" in restarted.output, restarted.output
    finally:
        if client is not None:
            client.close()
        codes = system.stop()
        system.kill()
    assert codes == {"demo_collector": 0}, codes
    _clean({"demo_collector": system.processes["demo_collector"].output})
