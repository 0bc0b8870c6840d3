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
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from pndmp_ros.store import DemoStore  # noqa: E402
from pndmp_ros import conversions as cv  # noqa: E402
from pndmp_ros import qos  # noqa: E402
from pndmp_ros._node import message_type, rclpy_factory  # noqa: E402
from pndmp_ros.conversions import MessageFactory  # noqa: E402
from pndmp_ros.demo_collector import DemoCollector  # noqa: E402
from pndmp_ros.trajectory_server import TrajectoryServer  # noqa: E402

from rclpy_helpers import GOAL, plan_request, reach_demo as _demo  # noqa: E402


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
    assert qos.LATCHED_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.LATCHED_QOS.reliability == ReliabilityPolicy.RELIABLE
    assert qos.LATCHED_QOS.depth == 1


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


def _teach(pub, label, factory, n=3):
    """Publish ``n`` demonstrations and label each positive (retrying until it is stored)."""
    deadline = time.monotonic() + 10
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    for k in range(n):
        t, p = _demo(k)
        pub.publish(cv.arrays_to_path(factory, t, p, frame_id="world", stamp=10.0 + k))
        deadline = time.monotonic() + 10
        while True:
            resp = _call(label, SetBool.Request(data=True))
            if resp.success or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        assert resp.success, resp.message


def _property_factory():
    factory = rclpy_factory()
    factory._by_slots = False           # the fallback: fields assigned through properties
    return factory


def test_the_rclpy_factory_fills_slots_on_jazzy_and_honours_check_fields(monkeypatch):
    assert rclpy_factory().builds_by_slots      # the generated classes of this rclpy agree
    monkeypatch.setenv("ROS_PYTHON_CHECK_FIELDS", "1")
    assert not rclpy_factory().builds_by_slots  # checks asked for: the checked setters


@pytest.mark.parametrize("make_factory", [rclpy_factory, _property_factory],
                         ids=["slots", "properties"])
def test_fast_path_builds_the_same_path_as_the_generic_factory(make_factory):
    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.001, 0.02, 400))
    positions = rng.normal(size=(400, 3))
    generic = MessageFactory(message_type, sequences="array")
    for q in (cv.yaw_to_quaternion(0.3), rng.normal(size=(400, 4))):
        fast = cv.arrays_to_path(make_factory(), times, positions, frame_id="world",
                                 stamp=1700000000.25, orientations=q)
        slow = cv.arrays_to_path(generic, times, positions, frame_id="world",
                                 stamp=1700000000.25, orientations=q)
        assert isinstance(fast, Path) and fast == slow
        # what the wire means, not its bytes: CDR alignment padding is not initialised under
        # every RMW (Fast DDS), so equal messages may serialise to different bytes
        wire = deserialize_message(serialize_message(fast), Path)
        assert wire == slow and deserialize_message(serialize_message(slow), Path) == fast
        back = cv.path_to_arrays(wire)
        np.testing.assert_array_equal(back.positions, positions)
        np.testing.assert_allclose(back.stamps, 1700000000.25 + times, rtol=0, atol=1e-9)


def test_the_collector_takes_its_negative_building_from_parameters(ros, tmp_path):
    context, add, _ = ros
    node = add(DemoCollector(context=context, namespace="p", parameter_overrides=[
        Parameter("data_dir", value=str(tmp_path / "data")),
        Parameter("negative_mode", value="informative"), Parameter("target_push", value=1.5),
        Parameter("target_gain", value=0.4), Parameter("target_ramp", value=20),
        Parameter("target_margin", value=0.01)]))
    core = node.core
    assert (core.negative_mode, core.target_push, core.target_gain, core.target_ramp,
            core.target_margin) == ("informative", 1.5, 0.4, 20, 0.01)
    default = add(DemoCollector(context=context, namespace="q", parameter_overrides=[
        Parameter("data_dir", value=str(tmp_path / "other"))]))
    assert default.core.negative_mode == "target"


def test_planned_path_and_markers_reach_a_late_subscriber(ros, tmp_path):
    context, add, thread = ros
    data_dir = tmp_path / "data"
    model_path = str(data_dir / "model.json")
    add(TrajectoryServer(context=context, namespace="v", parameter_overrides=[
        Parameter("model_path", value=model_path)]))
    add(DemoCollector(context=context, namespace="v", parameter_overrides=[
        Parameter("data_dir", value=str(data_dir)), Parameter("n_components", value=3)]))
    client = add(rclpy.create_node("viewer", namespace="v", context=context))
    thread.start()
    f = rclpy_factory()
    pub = client.create_publisher(Path, "demonstrations", qos.PATH_QOS)
    label = client.create_client(SetBool, "label_demonstration")
    _teach(pub, label, f)
    assert _call(client.create_client(Trigger, "retrain"), Trigger.Request(),
                 timeout=120).success
    request = plan_request()
    plan = _call(client.create_client(GetPlan, "plan"), request).plan
    deadline = time.monotonic() + 10
    while len(plan.poses) == 0 and time.monotonic() < deadline:
        time.sleep(0.1)
        plan = _call(client.create_client(GetPlan, "plan"), request).plan
    assert len(plan.poses) > 10
    # subscribers that come after the fact still get the newest of each (transient local)
    plans, arrays = [], []
    client.create_subscription(Path, "planned_path", plans.append, qos.LATCHED_QOS)
    client.create_subscription(MarkerArray, "demonstrations_markers", arrays.append,
                               qos.LATCHED_QOS)
    deadline = time.monotonic() + 10
    while not (plans and arrays) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert plans and plans[-1] == plan
    strips = [m for m in arrays[-1].markers if m.ns == "demonstrations" and m.action == 0]
    with DemoStore.open_dir(data_dir) as store:
        rows = store.list()
    assert sorted(m.id for m in strips) == [d.id for d in rows]
    assert all(m.color.g > 0.5 and m.color.r < 0.5 for m in strips)      # all positive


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

    request = plan_request()
    assert len(_call(plan, request).plan.poses) == 0          # no model yet

    _teach(pub, label, f)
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
