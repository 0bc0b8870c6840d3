"""Two ``sim.launch.py`` with different ``namespace:=`` on one ROS domain do not see each other.

Both robots run their four nodes; every topic and service of each is under its namespace
(``joint_states`` included); demonstrations, labels, the model, plans, rollouts and markers
of robot A never reach robot B. Then SIGINT to both process groups: every node exits 0.
Skipped where rclpy or the ``ros2`` command is missing.
"""
import json
import os
import shutil
import tempfile
import threading
import time

import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")
pytest.importorskip("launch_ros", reason="launch_ros (ROS 2 Jazzy) is not installed")
if shutil.which("ros2") is None:
    pytest.skip("the ros2 command is not on PATH (source a ROS 2 Jazzy setup)",
                allow_module_level=True)

from launch_harness import NODES, Launch  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from pndmp_ros import conversions as cv  # noqa: E402
from pndmp_ros import qos  # noqa: E402
from pndmp_ros._logic.wiring import ENDPOINTS  # noqa: E402
from pndmp_ros._node import rclpy_factory  # noqa: E402
from pndmp_ros.store import DemoStore  # noqa: E402

from rclpy_helpers import plan_request, reach_demo as _demo  # noqa: E402


class Client:
    """One rclpy node that talks to both robots, spun on a background thread."""

    def __init__(self):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("pndmp_two_namespaces_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def call(self, srv_type, name, request, timeout=120.0):
        client = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=60.0), name
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert future.done(), f"no answer from {name}"
        return future.result()

    def collect(self, msg_type, name, profile):
        got = []
        self.node.create_subscription(msg_type, name, got.append, profile)
        return got

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.thread.join(timeout=5)


def _wait(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.05)


def _plan(client, ns):
    return client.call(GetPlan, f"/{ns}/plan", plan_request()).plan


def test_two_robots_in_two_namespaces_are_isolated():
    tag = os.getpid()
    robots = {"a": f"pndmp_robot_a_{tag}", "b": f"pndmp_robot_b_{tag}"}
    dirs = {k: tempfile.mkdtemp(prefix=f"pndmp_{k}_") for k in robots}
    launches = {}
    client = None
    try:
        for k, ns in robots.items():
            launches[k] = Launch("sim.launch.py", {"namespace": ns, "data_dir": dirs[k],
                                                   "camera_rate": "5.0"})
        for k, launch in launches.items():
            assert launch.wait_ready(timeout=180), f"robot {k} did not start:\n{launch.output}"
        client = Client()
        a, b = robots["a"], robots["b"]

        # every endpoint of every node exists under each namespace, and nothing of ours
        # outside them (joint_states is relative now)
        expected = {e.name for es in ENDPOINTS.values() for e in es if e.kind != "srv"}
        topics = set()

        def all_topics_seen():
            topics.clear()
            topics.update(n for n, _ in client.node.get_topic_names_and_types())
            return all(f"/{ns}/{name}" in topics for ns in (a, b) for name in expected)

        _wait(all_topics_seen, 60, "every topic of both robots")
        assert "/joint_states" not in topics
        ours = {t for t in topics if not t.startswith(("/rosout", "/parameter_events"))}
        assert all(t.startswith((f"/{a}/", f"/{b}/")) for t in ours), sorted(ours)
        joints = {k: client.collect(JointState, f"/{ns}/joint_states", qos.SENSOR_QOS)
                  for k, ns in robots.items()}
        _wait(lambda: joints["a"] and joints["b"], 30, "joint states of both robots")

        models = {k: client.collect(String, f"/{ns}/model", qos.MODEL_QOS)
                  for k, ns in robots.items()}
        markers = {k: client.collect(MarkerArray, f"/{ns}/demonstrations_markers",
                                     qos.LATCHED_QOS) for k, ns in robots.items()}
        rollouts = {k: client.collect(Path, f"/{ns}/rollouts", qos.PATH_QOS)
                    for k, ns in robots.items()}

        # robot A learns from three demonstrations; robot B sees none of it
        f = rclpy_factory()
        demos = client.node.create_publisher(Path, f"/{a}/demonstrations", qos.PATH_QOS)
        _wait(lambda: demos.get_subscription_count() >= 1, 60, "robot A's collector")
        for k in range(3):
            t, p = _demo(k)
            demos.publish(cv.arrays_to_path(f, t, p, frame_id="world", stamp=10.0 + k))
            _wait(lambda: client.call(SetBool, f"/{a}/label_demonstration",
                                      SetBool.Request(data=True)).success, 30,
                  "the demonstration to be stored and labelled")
        answer = client.call(Trigger, f"/{a}/retrain", Trigger.Request(), timeout=240)
        assert answer.success, answer.message
        _wait(lambda: models["a"], 30, "robot A's model")
        assert json.loads(models["a"][-1].data)["format"] == "pndmp-model"
        _wait(lambda: len(_plan(client, a).poses) > 0, 30, "a plan from robot A")
        assert len(_plan(client, b).poses) == 0            # robot B has no model
        assert client.call(Trigger, f"/{b}/retrain", Trigger.Request()).success is False

        # a plan executed on robot A gives a rollout on A only
        first = cv.path_to_arrays(_plan(client, a))
        execute = client.node.create_publisher(Path, f"/{a}/execute", qos.PATH_QOS)
        _wait(lambda: execute.get_subscription_count() >= 2, 60, "robot A's bridge")
        execute.publish(cv.arrays_to_path(f, first.stamps - first.stamps[0], first.positions,
                                          frame_id="world", stamp=first.stamp))
        _wait(lambda: rollouts["a"], 90, "robot A's rollout")

        def strips(k):
            return {m.id for m in markers[k][-1].markers if m.ns == "demonstrations"
                    and m.action == 0} if markers[k] else None

        _wait(lambda: strips("a") is not None and len(strips("a")) == 4, 30,
              "robot A's markers of 3 demonstrations and 1 rollout")
        time.sleep(2.0)                                    # room for anything to leak
        assert models["b"] == [] and rollouts["b"] == []
        assert strips("b") in (None, set())
        for k, count in (("a", 4), ("b", 0)):
            with DemoStore.open_dir(dirs[k]) as store:
                assert store.counts()["total"] == count, k
    finally:
        if client is not None:
            client.close()
        for launch in launches.values():
            launch.interrupt_group()
        codes = {}
        for k, launch in launches.items():
            try:
                codes[k] = launch.wait(timeout=60)
            except Exception:  # noqa: BLE001 - killed; reported below
                codes[k] = None
    for k, launch in launches.items():
        assert codes[k] == 0, launch.output
        assert launch.node_exits() == {node: "clean" for node in NODES}, launch.output
        assert "Traceback" not in launch.output, launch.output
