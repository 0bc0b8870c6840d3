"""The four node cores wired in-process exactly as the nodes wire them, on PyBullet.

Messages travel through :class:`ros_helpers.Bus`, which routes them by the wiring table the rclpy
nodes use and serialises each one to CDR and back with its Jazzy type. The loop: the camera
frame goes to the detector, whose ``bottle_pose`` is where the plan starts; demonstrations in
-> label -> retrain -> ``model`` -> the server swaps it -> ``plan`` -> ``execute`` in the
bridge -> a collided rollout, its contacts and (``auto_mark_collisions``) ``mark_negative``
-> the collector marks it and builds the informative negative -> retrain (warm start) -> a
new model and a changed plan.
"""
import numpy as np
import pytest
from ros_helpers import Bus, path_msg, plan_request

from pndmp_core.dagger import Contact, informative_negative
from pndmp_core.perception import BottleDetector
from pndmp_core.store import DemoStore
from pndmp_ros import conversions as cv
from pndmp_ros._logic import (
    BottleDetectorCore,
    DemoCollectorCore,
    SimBridgeNodeCore,
    TrajectoryServerCore,
)
from pndmp_ros.parameters import SIM_CAMERA_POSE
from pndmp_sim_bridge import GraspScene, SimBridgeCore

HEIGHT = 0.14      # m above the cap: where the motion starts
SPAN = 0.30        # m travelled in -x
PILLAR = ((0.03, 0.02, 0.10), 0.30)   # half extents, centre height (m): an unmodelled obstacle


def _demos(start, goal, n_demos=6, n=100, duration=2.0):
    """Demonstrations bulging alternately to +y and -y around the straight line."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    u = s**3 * (10 - 15 * s + 6 * s**2)
    out = []
    for k in range(n_demos):
        p = start + (goal - start) * u[:, None]
        p[:, 1] += (0.20 + 0.01 * k) * (-1) ** k * np.sin(np.pi * u)
        p[:, 2] += 0.02 * (1 + 0.3 * k) * np.sin(np.pi * u)
        out.append((t, p))
    return out


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    data_dir = tmp_path_factory.mktemp("data")
    probe = GraspScene(seed=0)
    cap = probe.cap_top_center()
    probe.close()
    mid = cap + np.array([-SPAN / 2, 0.0, 0.0])
    scene = GraspScene(seed=0, obstacles=[(PILLAR[0], (mid[0], mid[1], PILLAR[1]))])
    from ros_helpers import make_typestore

    typestore, aliases = make_typestore()
    factory = cv.MessageFactory.from_typestore(typestore, aliases)
    bus = Bus(typestore)
    store = DemoStore.open_dir(data_dir)
    server = TrajectoryServerCore(factory, negative_weight=0.5)
    collector = DemoCollectorCore(store, model_path=data_dir / "model.json", factory=factory,
                                  publish=bus.publisher("demo_collector"),
                                  model_params={"n_components": 4, "negative_weight": 0.5,
                                                "random_state": 0})
    bridge = SimBridgeNodeCore(SimBridgeCore(scene), factory,
                               publish=bus.publisher("sim_bridge"), auto_mark_collisions=True)
    detector = BottleDetectorCore(BottleDetector(), factory,
                                  publish=bus.publisher("bottle_detector"),
                                  world_from_camera=SIM_CAMERA_POSE)
    for node, core in (("trajectory_server", server), ("demo_collector", collector),
                       ("sim_bridge", bridge), ("bottle_detector", detector)):
        bus.attach(node, core)
    yield {"bus": bus, "factory": factory, "scene": scene, "store": store, "server": server,
           "collector": collector, "sim": bridge, "cap": cap}
    collector.shutdown()
    store.close()
    scene.close()


def test_camera_to_detector_gives_the_bottle_pose(world):
    bus = world["bus"]
    bus.now = 5.0
    world["scene"].reset_robot()
    world["sim"].on_camera_timer(bus.now)       # what the node's camera timer calls
    (pose,) = bus.messages("bottle_pose")
    position, quat, frame, stamp = cv.pose_stamped_to_arrays(pose)
    assert frame == "world" and stamp == 5.0
    np.testing.assert_allclose(position, world["cap"], atol=0.003)
    _, yaw = world["scene"].bottle_state()
    assert abs(np.angle(np.exp(1j * (cv.quaternion_to_yaw(quat) - yaw)))) < np.radians(5)
    assert len(bus.messages("/joint_states")) == 1
    world["detected"] = position


def test_demonstrations_label_retrain_plan_execute_mark_retrain(world):
    bus, f, store = world["bus"], world["factory"], world["store"]
    start = world["detected"] + np.array([0.0, 0.0, HEIGHT])
    goal = start + np.array([-SPAN, 0.0, 0.0])
    for k, (t, p) in enumerate(_demos(start, goal)):
        bus.deliver("/pndmp/demonstrations", path_msg(f, t, p, stamp=10.0 + k))
        resp = bus.call("label_demonstration",
                        f.make("std_srvs/srv/SetBool_Request", data=True))
        assert resp.success, resp.message
    resp = bus.call("retrain", f.make("std_srvs/srv/Trigger_Request"))
    assert resp.success and "fresh fit" in resp.message, resp.message
    assert world["server"].model_version == 1          # the model went over the topic

    bus.now = 100.0
    first = bus.call("plan", plan_request(f, start, goal)).plan
    first_arrays = cv.path_to_arrays(first)
    np.testing.assert_allclose(first_arrays.positions[0], start, atol=1e-12)
    assert np.linalg.norm(first_arrays.positions[-1] - goal) < 0.01

    # execute the plan in the bridge: the pillar is in the way
    world["scene"].reset_robot()
    bus.deliver("/pndmp/execute", first)
    (collided,) = bus.messages("rollout_collided")
    assert collided.data
    (contacts_msg,) = bus.messages("rollout_contacts")
    assert len(contacts_msg.poses) > 0
    assert len(bus.messages("mark_negative")) == 1     # auto_mark_collisions
    (rollout,) = store.list(source="rollout")
    assert rollout.label == "negative"
    assert rollout.stamp == 100.0 and len(rollout.contacts) == len(contacts_msg.poses)

    # the negative the collector trains on is the informative negative of that rollout
    _, negatives, _, neg_ids = world["collector"].training_set()
    assert neg_ids == [rollout.id]
    contacts = [Contact(index=c["index"], point=np.asarray(c["point"]),
                        normal=np.asarray(c["normal"]), depth=c["depth"])
                for c in rollout.contacts]
    push = world["collector"].negative_push
    if len(rollout.points) < len(first_arrays.positions):
        expected = informative_negative(first_arrays.positions, contacts, push=push,
                                        executed=rollout.points)
    else:
        expected = informative_negative(rollout.points, contacts, push=push)
    # ... up to the model's duration (x = 1): the settling tail is executed, not learned
    model = world["collector"]._trained[0]
    keep = int(np.sum(first_arrays.times <= model.duration_ * (1 + 1e-9)))
    assert keep < len(first_arrays.times)
    np.testing.assert_allclose(negatives[0]["times"], first_arrays.times[:keep], atol=2e-9)
    np.testing.assert_allclose(negatives[0]["positions"], expected[:keep], atol=1e-9)
    np.testing.assert_array_equal(negatives[0]["goal"], first_arrays.positions[-1])
    # the contacts are on the pillar side of the robot: normals point into the obstacle,
    # whose centre is on the straight line between start and goal
    mid = (start + goal) / 2
    for c in contacts:
        assert np.dot(c.normal, mid - c.point) > -0.05

    resp = bus.call("retrain", f.make("std_srvs/srv/Trigger_Request"))
    assert resp.success and "warm start, +0 positives, +1 negatives" in resp.message, \
        resp.message
    assert world["server"].model_version == 2
    second = cv.path_to_arrays(bus.call("plan", plan_request(f, start, goal)).plan)
    n = min(len(second.positions), len(first_arrays.positions))
    assert np.abs(second.positions[:n] - first_arrays.positions[:n]).max() > 1e-4
    assert len(bus.messages("model")) == 2
