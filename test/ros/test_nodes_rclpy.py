"""The rclpy nodes in-process: parameters, descriptors, QoS, services and topics.

Skipped where rclpy cannot be imported; written to pass on ROS 2 Jazzy.
"""
import json
import os
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from pndmp_ros.store import DemoStore  # noqa: E402
from pndmp_ros import conversions as cv  # noqa: E402
from pndmp_ros import qos  # noqa: E402
from pndmp_ros._node import rclpy_factory  # noqa: E402
from pndmp_ros.demo_collector import DemoCollector  # noqa: E402
from pndmp_ros.trajectory_server import TrajectoryServer  # noqa: E402

START = np.array([0.4, -0.2, 0.3])
GOAL = np.array([0.5, 0.2, 0.2])


def _demo(k, n=60, duration=2.0):
    t = np.linspace(0.0, duration, n)
    s = t / duration
    p = START + (GOAL - START) * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    p[:, 2] += 0.1 * np.sin(np.pi * s) + 0.004 * k
    return t, p


@pytest.fixture
def ros():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    thread = threading.Thread(target=executor.spin, daemon=True)
    yield context, add, thread
    executor.shutdown()
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown(context=context)
    if thread.is_alive():
        thread.join(timeout=5)


def _call(client, request, timeout=30.0):
    assert client.wait_for_service(timeout_sec=timeout)
    future = client.call_async(request)
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert future.done(), "service call timed out"
    return future.result()


def test_qos_constants():
    assert qos.MODEL_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.MODEL_QOS.reliability == ReliabilityPolicy.RELIABLE
    assert qos.MODEL_QOS.depth == 1
    assert qos.PATH_QOS.reliability == ReliabilityPolicy.RELIABLE and qos.PATH_QOS.depth == 10
    assert qos.SENSOR_QOS.reliability == ReliabilityPolicy.BEST_EFFORT


def test_factory_builds_rclpy_messages():
    f = rclpy_factory()
    msg = cv.arrays_to_path(f, np.linspace(0, 1, 5), np.ones((5, 3)), frame_id="world",
                            stamp=3.5)
    assert isinstance(msg, Path) and isinstance(msg.poses[0], PoseStamped)
    back = cv.path_to_arrays(msg)
    np.testing.assert_allclose(back.times, np.linspace(0, 1, 5), atol=2e-9)
    img = cv.array_to_image(f, np.arange(24, dtype=np.uint8).reshape(2, 4, 3), "rgb8",
                            frame_id="c", stamp=0.0)
    np.testing.assert_array_equal(cv.image_to_array(img),
                                  np.arange(24, dtype=np.uint8).reshape(2, 4, 3))
    camera = type("C", (), {"fx": 1.0, "fy": 2.0, "cx": 3.0, "cy": 4.0, "width": 8,
                            "height": 6})()
    info = cv.camera_model_to_info(f, camera, frame_id="c", stamp=0.0)
    assert cv.camera_info_to_intrinsics(info)["fy"] == 2.0


def test_trajectory_server_parameters_and_descriptors(ros, tmp_path):
    context, add, thread = ros
    node = add(TrajectoryServer(context=context, parameter_overrides=[
        Parameter("model_path", value=str(tmp_path / "none.json"))]))
    descriptor = node.describe_parameter("negative_weight")
    assert descriptor.floating_point_range[0].to_value == 2.0
    assert "[dimensionless]" in descriptor.description and not descriptor.read_only
    assert node.describe_parameter("duration").read_only
    refused = node.set_parameters([Parameter("negative_weight", value=-1.0)])[0]
    assert not refused.successful
    result = node.set_parameters([Parameter("negative_weight", value=0.8)])[0]
    assert result.successful and node.core.negative_weight == 0.8
    assert not node.set_parameters([Parameter("duration", value=2.0)])[0].successful


def test_server_and_collector_over_topics_and_services(ros, tmp_path):
    context, add, thread = ros
    data_dir = tmp_path / "data"
    model_path = str(data_dir / "model.json")
    server = add(TrajectoryServer(context=context, namespace="t", parameter_overrides=[
        Parameter("model_path", value=model_path)]))
    add(DemoCollector(context=context, namespace="t", parameter_overrides=[
        Parameter("data_dir", value=str(data_dir)), Parameter("n_components", value=3)]))
    client = add(rclpy.create_node("client", namespace="t", context=context))
    thread.start()
    f = rclpy_factory()
    plan = client.create_client(GetPlan, "plan")
    label = client.create_client(SetBool, "label_demonstration")
    retrain = client.create_client(Trigger, "retrain")
    models = []
    client.create_subscription(String, "model", models.append, qos.MODEL_QOS)
    pub = client.create_publisher(Path, "demonstrations", qos.PATH_QOS)

    request = GetPlan.Request()
    request.start.pose.position.x, request.start.pose.position.y, \
        request.start.pose.position.z = START
    request.goal.pose.position.x, request.goal.pose.position.y, \
        request.goal.pose.position.z = GOAL
    assert len(_call(plan, request).plan.poses) == 0          # no model yet

    deadline = time.monotonic() + 10
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    for k in range(3):
        t, p = _demo(k)
        pub.publish(cv.arrays_to_path(f, t, p, frame_id="world", stamp=10.0 + k))
        deadline = time.monotonic() + 10
        while True:
            resp = _call(label, SetBool.Request(data=True))
            if resp.success or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        assert resp.success, resp.message
    resp = _call(retrain, Trigger.Request(), timeout=120)
    assert resp.success, resp.message
    deadline = time.monotonic() + 10
    while not models and time.monotonic() < deadline:
        time.sleep(0.05)
    assert models and json.loads(models[0].data)["format"] == "pndmp-model"
    deadline = time.monotonic() + 10
    while server.core.model_version < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    answer = _call(plan, request).plan
    assert len(answer.poses) > 10
    end = answer.poses[-1].pose.position
    assert np.linalg.norm([end.x - GOAL[0], end.y - GOAL[1], end.z - GOAL[2]]) < 0.02
    assert os.path.exists(model_path)
    with DemoStore.open_dir(data_dir) as store:
        assert store.counts()["positive"] == 3
