"""The four node cores wired in-process exactly as the nodes wire them, on PyBullet.

Messages travel through :class:`ros_helpers.Bus`, which routes them by the wiring table the rclpy
nodes use and serialises each one to CDR and back with its Jazzy type. The loop: the camera
frame goes to the detector, whose ``bottle_pose`` is where the plan starts; demonstrations in
-> label -> retrain -> ``model`` -> the server swaps it -> ``plan`` -> ``execute`` in the
bridge -> a collided rollout, its contacts and (``auto_mark_collisions``) ``mark_negative``
-> the collector marks it and builds the target negative -> retrain (warm start) -> a
new model -> plan again, until a plan executes without collision (at most ``MAX_CYCLES``).

The scenario (issue 9, section 6): the operator moves the hand 0.30 m in -x, 0.14 m above the
cap, and always passes on the +y side of where a pillar stands, with a natural variation: arc
widths uniform in 9-13 cm, heights in 1-4 cm (6 demonstrations per seed). The pillar (6 x 4 x
20 cm, unmodelled) stands beside the straight line at mid-span, on the inside of the arcs; the
open hand reaches about 10 cm from the grasp target to -y and hits its vertical edges. For each
seed and each declared depth in ``DEPTHS`` it is placed (moved along y, Newton on the kinematic
rollout's clearance) so that that seed's first plan penetrates it by that depth: the scenario's
definition, not a calibration to where the loop works. Seeds ``SEEDS`` and depths were
declared before measuring.

The collector builds the target loop's negatives (``negative_mode="target"``, method 7.6): one
negative per task, the lambda = 0 plan displaced by every failure region's integral target, as
a force-domain bump, and publishes the stored contacts on ``constraints``. The trajectory
server plans as the node does by default, guarded (``plan_mode="guarded"``: the DAgger loop's
line search on lambda per request against those contacts, issue 17). The shape of the
server's own plans is checked: the final plan's RMSE to the first plan (the lambda = 0 plan)
outside the failure windows (contacts +- ``WINDOW`` samples) must be at most
``SHAPE_FRACTION`` of the demonstrations' spread (RMSE about their mean), the bound of the
DAgger guard (section 3). The contacts travel with their times (``rollout_contacts``' pose
stamps), which name the rollout samples the tip was at.

The test asserts the wiring in every cycle of every run, that every first plan collides, and
that every case clears within ``MAX_CYCLES`` with the shape bound except the cases listed in
``MEASURED_FAILURES`` (what this code measured; docs/decisions/dagger.md), which are asserted
to be exactly the failing ones, so that a regression and a fix both show.
"""
import re
from types import SimpleNamespace

import numpy as np
import pytest
from ros_helpers import Bus, make_typestore, path_msg, plan_request

from pndmp_core.dagger import TargetLoopSettings, demos_spread
from pndmp_perception import BottleDetector
from pndmp_ros.store import DemoStore
from pndmp_ros import conversions as cv
from pndmp_ros._logic import (
    BottleDetectorCore,
    DemoCollectorCore,
    SimBridgeNodeCore,
    TrajectoryServerCore,
)
from pndmp_ros.parameters import SIM_CAMERA_POSE, collector_model_params
from pndmp_sim_bridge import GraspScene, SimBridgeCore
from pndmp_sim_bridge.scenarios import pillar_arcs

HEIGHT = 0.14      # m above the cap: where the motion starts
SPAN = 0.30        # m travelled in -x
PILLAR_HALF = (0.03, 0.02, 0.10)   # m, half extents of the unmodelled pillar
PILLAR_Z = 0.30     # m, centre height: it spans the hand's height
PILLAR_Y0 = -0.06   # m from the straight line: where the calibration starts (clear of the hand)
DEPTHS = (0.003, 0.008, 0.015)   # m, how deep each seed's first plan goes into the pillar
SEEDS = (0, 1, 2)
MAX_CYCLES = 6     # plan -> execute -> mark -> retrain rounds allowed to clear the pillar
WINDOW = 30        # samples: the failure windows excluded from the shape bound
SHAPE_FRACTION = 0.5
SHAPE_MARGIN = 1.05
"""A final shape within 5 % above ``SHAPE_FRACTION`` counts as within: the plans sit at the
guard's choices, whose last digits depend on the BLAS (one case measured 0.4998)."""
GUARD = TargetLoopSettings()     # the collector's and the server's default settings
MODEL = collector_model_params()
"""The collector node's fresh fit with its default parameters: what the node runs (the target
mode adds the loop's own model settings, ``DemoCollectorCore.fit_params``)."""
MEASURED_FAILURES = {
    (2, 0.008): "cleared at cycle 2, but no lambda within the guard's bound cleared the stored "
                "contacts: the bound widened to 4.5 mm (3.3 mm), the final shape 1.01 of the "
                "spread by this test's windows",
    (2, 0.015): "cleared at cycle 2 within the guard's bound (its window: 60 samples), but the "
                "final plan's shape with this test's 30-sample windows is 0.57 of the spread",
}
"""(seed, depth) -> why: the cases this code does not clear within MAX_CYCLES with the shape
bound (measured with the collector's default model, issue 17)."""


@pytest.fixture(scope="module")
def cap():
    probe = GraspScene(seed=0)
    try:
        return probe.cap_top_center()
    finally:
        probe.close()


def _wire(data_dir, cap):
    """The four cores on one bus, the pillar beside the line at ``PILLAR_Y0``."""
    pillar = np.array([cap[0] - SPAN / 2, cap[1] + PILLAR_Y0, PILLAR_Z])
    scene = GraspScene(seed=0, obstacles=[(PILLAR_HALF, tuple(pillar))])
    typestore, aliases = make_typestore()
    factory = cv.MessageFactory.from_typestore(typestore, aliases)
    bus = Bus(typestore)
    store = DemoStore.open_dir(data_dir)
    server = TrajectoryServerCore(factory, negative_weight=0.5, plan_mode="guarded")
    collector = DemoCollectorCore(store, model_path=data_dir / "model.json", factory=factory,
                                  publish=bus.publisher("demo_collector"),
                                  model_params=MODEL)
    bridge = SimBridgeNodeCore(SimBridgeCore(scene), factory,
                               publish=bus.publisher("sim_bridge"), auto_mark_collisions=True)
    detector = BottleDetectorCore(BottleDetector(), factory,
                                  publish=bus.publisher("bottle_detector"),
                                  world_from_camera=SIM_CAMERA_POSE)
    for node, core in (("trajectory_server", server), ("demo_collector", collector),
                       ("sim_bridge", bridge), ("bottle_detector", detector)):
        bus.attach(node, core)
    return {"bus": bus, "factory": factory, "scene": scene, "store": store, "server": server,
            "collector": collector, "sim": bridge, "cap": cap, "pillar": pillar}


def _close(world):
    world["collector"].shutdown()
    world["store"].close()
    world["scene"].close()


@pytest.fixture
def world(tmp_path, cap):
    w = _wire(tmp_path, cap)
    yield w
    _close(w)


def _detect(world):
    """Camera timer -> image -> detector -> ``bottle_pose``; returns the pose's position."""
    bus = world["bus"]
    bus.now = 5.0
    world["scene"].reset_robot()
    world["sim"].on_camera_timer(bus.now)       # what the node's camera timer calls
    (pose,) = bus.messages("bottle_pose")
    position, quat, frame, stamp = cv.pose_stamped_to_arrays(pose)
    return position, quat, frame, stamp


def test_camera_to_detector_gives_the_bottle_pose(world):
    position, quat, frame, stamp = _detect(world)
    assert frame == "world" and stamp == 5.0
    np.testing.assert_allclose(position, world["cap"], atol=0.003)
    _, yaw = world["scene"].bottle_state()
    assert abs(np.angle(np.exp(1j * (cv.quaternion_to_yaw(quat) - yaw)))) < np.radians(5)
    world["sim"].on_joint_state_timer(5.0)
    assert len(world["bus"].messages("joint_states")) == 1


def _place_pillar(world, y):
    scene = world["scene"]
    world["pillar"] = np.array([world["pillar"][0], world["cap"][1] + y, PILLAR_Z])
    scene.client.resetBasePositionAndOrientation(scene.obstacle_ids[0],
                                                 tuple(world["pillar"]), (0.0, 0.0, 0.0, 1.0))


def _calibrate_pillar(world, plan, depth, y=PILLAR_Y0, tol=1e-4):
    """Move the pillar along y until ``plan`` penetrates it by ``depth`` (m); returns its y.

    The clearance of the kinematic rollout (to the nearest body within 5 cm: the pillar, here)
    falls one for one as the pillar moves to +y, towards the hand: Newton steps from ``y``.
    """
    for _ in range(30):
        _place_pillar(world, y)
        world["scene"].reset_robot()
        clearance = world["sim"].execute(plan).min_clearance     # played, not published
        if abs(clearance + depth) < tol:
            return y
        y += clearance + depth
    raise AssertionError(f"pillar calibration did not converge (clearance {clearance})")


def _check_negative(world, plan, contacts):
    """The collector trains on ONE negative: the lambda = 0 plan moved into the pillar."""
    _, negatives, _, neg_ids = world["collector"].training_set()
    assert len(negatives) == 1          # every rollout of the task went into one negative
    model = world["collector"]._trained[0]
    (neg,) = negatives
    # ... up to the model's duration (x = 1): the settling tail is executed, not learned
    keep = int(np.sum(plan.times <= model.duration_ * (1 + 1e-9)))
    assert keep < len(plan.times)
    np.testing.assert_allclose(neg["times"], plan.times[:keep], atol=2e-9)
    p0 = model.generate(neg["start"], neg["goal"], duration=float(neg["times"][-1]),
                        n_points=keep, negative_weight=0.0, settle=False).position
    offset = neg["positions"] - p0
    # a force bump's response along one direction: rank one, one-signed, into the pillar (-y)
    u, sv, _ = np.linalg.svd(offset, full_matrices=False)
    assert sv[1] <= 1e-9 * sv[0]
    profile = u[:, 0] * np.sign(u[np.argmax(np.abs(u[:, 0])), 0])
    assert profile.min() >= -1e-3 * profile.max()
    deepest = max(contacts, key=lambda c: c.depth).index
    assert offset[deepest, 1] < 0
    # the planned goal (the first rollout's settled plan end; later plans end within 0.1 mm)
    np.testing.assert_allclose(neg["goal"], plan.positions[-1], atol=1e-4)


def _dagger_over_the_bus(world, seed, depth, detected=None, pillar_y=PILLAR_Y0):
    """Demonstrations -> label -> retrain -> (plan -> execute -> mark -> retrain)*; the plans.

    ``detected``: the bottle position from an earlier run on the same scene (the camera ->
    detector step is then skipped), else it is detected here. ``pillar_y``: where the pillar
    calibration starts.
    """
    bus, f, store = world["bus"], world["factory"], world["store"]
    if detected is None:
        detected = _detect(world)[0]
    start = detected + np.array([0.0, 0.0, HEIGHT])
    goal = start + np.array([-SPAN, 0.0, 0.0])
    for k, (t, p) in enumerate(pillar_arcs(start, goal, seed)):
        bus.deliver("/pndmp/demonstrations", path_msg(f, t, p, stamp=10.0 + k))
        resp = bus.call("label_demonstration",
                        f.make("std_srvs/srv/SetBool_Request", data=True))
        assert resp.success, resp.message
    resp = bus.call("retrain", f.make("std_srvs/srv/Trigger_Request"))
    assert resp.success and "fresh fit" in resp.message, resp.message
    assert world["server"].model_version == 1          # the model went over the topic
    first = cv.path_to_arrays(bus.call("plan", plan_request(f, start, goal)).plan)
    pillar_y = _calibrate_pillar(world, first, depth, pillar_y)

    plans, collided, indices = [], [], []
    for cycle in range(1, MAX_CYCLES + 1):
        bus.now = 100.0 * cycle          # the stamp that ties plan, rollout and contacts
        plan_msg = bus.call("plan", plan_request(f, start, goal)).plan
        plan = cv.path_to_arrays(plan_msg)
        plans.append(plan)
        np.testing.assert_allclose(plan.positions[0], start, atol=1e-12)
        assert np.linalg.norm(plan.positions[-1] - goal) < 0.01

        # execute the plan in the bridge
        world["scene"].reset_robot()
        n_marks = len(bus.messages("mark_negative"))
        bus.deliver("/pndmp/execute", plan_msg)
        collided.append(bus.messages("rollout_collided")[-1].data)
        contacts_msg = bus.messages("rollout_contacts")[-1]
        rollout = store.list(source="rollout")[-1]
        assert len(store.list(source="rollout")) == cycle and rollout.stamp == bus.now
        if not collided[-1]:
            assert len(contacts_msg.poses) == 0 and rollout.label is None
            assert len(bus.messages("mark_negative")) == n_marks
            break
        assert len(contacts_msg.poses) > 0
        assert len(bus.messages("mark_negative")) == n_marks + 1   # auto_mark_collisions
        assert rollout.label == "negative"
        assert len(rollout.contacts) == len(contacts_msg.poses)
        contacts = [SimpleNamespace(index=c["index"], point=np.asarray(c["point"]),
                                    normal=np.asarray(c["normal"]), depth=c["depth"])
                    for c in rollout.contacts]
        if cycle == 1:
            # the scenario: the learned plan penetrates the pillar by the declared depth
            # (the clearance is calibrated; contact depths differ from it by a few tenths)
            assert 0.5 * depth < max(c.depth for c in contacts) < 1.5 * depth
        # the contacts are on the pillar, which the hand passes on its +y side: the normals
        # point from the robot into it, to -y
        lo = world["pillar"] - np.array(PILLAR_HALF) - 0.01
        hi = world["pillar"] + np.array(PILLAR_HALF) + 0.01
        for c in contacts:
            assert np.all(c.point > lo) and np.all(c.point < hi)
            assert c.normal[1] < 0
        _check_negative(world, plan, contacts)
        indices.extend(c.index for c in contacts)

        resp = bus.call("retrain", f.make("std_srvs/srv/Trigger_Request"))
        assert resp.success and "warm start, +0 positives, +1 negatives" in resp.message, \
            resp.message
        assert world["server"].model_version == cycle + 1
        assert len(bus.messages("model")) == cycle + 1

    return start, goal, plans, collided, indices, detected, pillar_y


def _shape_to_first(plans, indices, spread):
    """RMSE of the last plan to the first outside every failure window, / the demos' spread."""
    n = min(len(plans[0].positions), len(plans[-1].positions))
    d = np.linalg.norm(plans[-1].positions[:n] - plans[0].positions[:n], axis=1)
    outside = np.ones(n, bool)
    for i in indices:
        outside[max(0, i - WINDOW): i + WINDOW + 1] = False
    return float(np.sqrt(np.mean(d[outside] ** 2))) / spread


def test_demonstrations_label_retrain_then_dagger_until_collision_free(tmp_path, cap):
    outcomes, failed = {}, {}
    detected = None           # one scene (the bottle does not move): detected once
    for seed in SEEDS:
        pillar_y = PILLAR_Y0
        for depth in DEPTHS:
            world = _wire(tmp_path / f"seed{seed}-{depth}", cap)
            try:
                bus, f = world["bus"], world["factory"]
                start, goal, plans, collided, indices, detected, y = _dagger_over_the_bus(
                    world, seed, depth, detected, pillar_y)
                # the same seed's first plan is the same: the next depth starts from here
                pillar_y = y + (DEPTHS[DEPTHS.index(depth) + 1] - depth
                                if depth != DEPTHS[-1] else 0.0)
                # the first plan collided: whatever cleared the pillar is the negatives ...
                assert collided[0], f"seed {seed}: the scenario needs a first plan that collides"
                spread = demos_spread(pillar_arcs(start, goal, seed), len(plans[0].positions))
                shape = _shape_to_first(plans, indices, spread)
                outcomes[(seed, depth)] = (len(collided), not collided[-1], round(shape, 2))
                # the server's own word on its last plan: guarded, its shape (the guard's
                # measure: RMSE to the lambda = 0 plan outside shape_window around the
                # contacts) within the guard's bound, or the bound widened (a failure here)
                note = world["server"].plan(start, goal).message
                found = re.search(r"guarded: \d+ contacts near, min slack -?[\d.]+ mm, shape "
                                  r"([\d.]+) mm of bound [\d.]+ mm, ([a-z]+)\)", note)
                assert found, note
                model = world["server"].model
                n0 = len(model.generate(start, goal, negative_weight=0.0, settle=False).t)
                bound = GUARD.shape_bound_fraction * demos_spread(model.positive_paths_, n0)
                widened = found.group(2) == "bound"
                assert widened or float(found.group(1)) <= 1000 * bound + 0.05, (note, bound)
                if collided[-1] or widened or shape > SHAPE_FRACTION * SHAPE_MARGIN:
                    failed[(seed, depth)] = outcomes[(seed, depth)]
                    continue
                # ... acting through lambda: the last model at negative_weight 0 (its lambda = 0
                # fit sees the positives only) plans the first, colliding path again (the
                # playback is deterministic: that plan collided in cycle 1)
                server = world["server"]
                server.plan_mode = "fixed"
                server.set_negative_weight(0.0)
                try:
                    plain = cv.path_to_arrays(
                        bus.call("plan", plan_request(f, start, goal)).plan)
                finally:
                    server.plan_mode = "guarded"
                    server.set_negative_weight(0.5)
                np.testing.assert_allclose(plain.positions, plans[0].positions, atol=1e-9)
            finally:
                _close(world)
    print("\n(seed, depth m): (cycles, cleared, final shape / demos' spread)")  # pytest -s
    for case, outcome in outcomes.items():
        print(case, outcome)
    assert set(failed) == set(MEASURED_FAILURES), \
        f"cases not cleared within {MAX_CYCLES} cycles with the shape bound: {failed}; " \
        f"all (cycles, cleared, shape / spread): {outcomes}"
