"""The real-arm path over DDS, against the sim bridge speaking a real arm's interfaces.

Four processes: the trajectory server, the collector, the arm executor and the sim bridge with
``execute_paths`` false, so that, as on a real arm, plans reach the robot only as
``trajectory_msgs/JointTrajectory`` and the robot answers with ``joint_states`` (and, in the
sim, its contacts). The client does what an operator does:

1. teach by guiding the arm: ``record_demonstration(true)``, the arm moves along an arc (a
   scripted guided motion: a joint trajectory the test sends to the sim, which streams its
   ``joint_states``), ``record_demonstration(false)``, ``label_demonstration(true)``; three arcs
   that pass on one side of where the pillar will stand;
2. ``retrain``, ``plan`` (the hand pointing down), then an unmodelled pillar is placed so that
   the executed first plan goes 8 mm into it (the executor's IK and the sim's joint playback
   replayed in this process);
3. DAgger: move the arm home, ``execute`` -> the executor's joint trajectory -> the sim plays
   it and reports contacts and ``mark_negative`` -> the executor's rollout from
   ``joint_states`` -> ``retrain`` -> ``plan``, until a rollout is collision-free.

Every node exits 0 on SIGINT. DDS is on loopback (test/conftest.py).
"""
import numpy as np
import pytest

pytest.importorskip("rclpy", reason="rclpy (ROS 2 Jazzy) is not installed")

from pndmp_kinematics import KinematicChain  # noqa: E402
from pndmp_ros._logic.arm import ArmExecutorCore  # noqa: E402
from pndmp_ros._node import rclpy_factory  # noqa: E402
from pndmp_ros.store import DemoStore  # noqa: E402
from pndmp_ros.system import NodeSystem, UserClient  # noqa: E402
from pndmp_sim_bridge import GraspScene, SimBridgeCore  # noqa: E402
from pndmp_sim_bridge.scenarios import (  # noqa: E402
    PILLAR_HALF, PILLAR_Y0, pillar_arcs, pillar_scene, pillar_task, place_pillar)

DOWN = np.array([1.0, 0.0, 0.0, 0.0])      # the grasp target pointing down (x, y, z, w)
DEPTH = 0.008                               # m: how deep the first executed plan goes in
MAX_CYCLES = 6
NODES = ("trajectory_server", "demo_collector", "arm_executor", "sim_bridge")


def _trajectory(builder, chain, times, positions, initial, stamp):
    """Build the joint trajectory that moves the tip along ``positions`` from ``initial``."""
    joint_path = chain.inverse_path(positions, DOWN, initial, times=times)
    assert joint_path.success
    return builder.joint_trajectory(joint_path, times, stamp), joint_path.positions[-1]


def _move(client, builder, chain, times, positions, initial, stamp):
    """Send a joint trajectory to the sim and wait until its end is reported."""
    msg, end = _trajectory(builder, chain, times, positions, initial, stamp)
    before = client.count("rollout_collided")
    client.publish("joint_trajectory", msg)
    client.wait(lambda: client.count("rollout_collided") > before, 30, "the motion's end")
    return end


def _calibrate(cap, times, joints, depth, tol=2e-5):
    """Find the pillar centre where the joint path goes ``depth`` into it (Newton on y)."""
    scene, cap = pillar_scene(cap=cap)
    try:
        bridge, y = SimBridgeCore(scene), PILLAR_Y0
        for _ in range(30):
            center = place_pillar(scene, cap, y)
            clearance = bridge.execute_joints(times, joints).min_clearance
            if abs(clearance + depth) < tol:
                return center, clearance
            y += clearance + depth
    finally:
        scene.close()
    raise AssertionError(f"pillar calibration did not converge ({clearance})")


def test_record_train_plan_execute_as_joint_trajectories_until_clear(tmp_path):
    probe = GraspScene(seed=0)
    cap, urdf = probe.cap_top_center(), probe.urdf_text()
    probe.close()
    chain = KinematicChain.from_urdf(urdf, "panda_link0", "panda_grasptarget")
    builder = ArmExecutorCore(rclpy_factory(), publish=None)
    start, goal = pillar_task(cap)
    system = NodeSystem("arm", tmp_path, nodes=NODES, parameters={
        "sim_bridge": {"execute_paths": False, "auto_mark_collisions": True,
                       "camera_rate": 1.0}})
    client = None
    try:
        system.wait_ready(timeout=90)
        client = UserClient("arm")
        names, positions = client.latest_joint_state()
        rest = chain.joint_vector(names, positions)
        # home: the arm over the task's start, the hand down
        home = chain.inverse_path(start[None], DOWN, rest).positions[0]
        to_home = np.linspace(0.0, 1.0, 20)

        # 1. teach three arcs by guiding the arm, recording joint_states
        for k, (t, p) in enumerate(pillar_arcs(start, goal, seed=0, n_demos=3, n=60)):
            current = chain.joint_vector(*client.latest_joint_state())
            _move(client, builder, chain, to_home, np.linspace(
                chain.forward(current)[0], start, 20), current, stamp=1.0 + k)
            answer = client.call_set_bool("record_demonstration", True)
            assert answer.success, answer.message
            _move(client, builder, chain, t, p, home, stamp=10.0 + k)
            answer = client.call_set_bool("record_demonstration", False)
            assert answer.success and "recorded" in answer.message, answer.message
            assert client.label(True).success
        with DemoStore.open_dir(tmp_path) as store:
            rows = store.list()
        assert [r.label for r in rows] == ["positive"] * 3
        np.testing.assert_allclose(rows[0].points[0], start, atol=2e-3)   # FK of the arm

        # 2. train, plan, and place the pillar into the first executed plan
        assert client.retrain().success
        system.processes["trajectory_server"].wait_for("model 1 installed", 30)
        first = client.plan(start, goal, goal_orientation=DOWN)
        times = first.stamps - first.stamps[0]
        joints = chain.inverse_path(first.positions, first.orientations, home,
                                    times=times).positions
        center, clearance = _calibrate(cap, times, joints, DEPTH)
        text = " ".join(f"{v:.6f}" for v in (*PILLAR_HALF, *center))
        assert client.set_parameter("sim_bridge", "obstacles", text).successful

        # 3. DAgger over joint trajectories
        collided, models = [], 1
        for cycle in range(1, MAX_CYCLES + 1):
            plan = client.plan(start, goal, goal_orientation=DOWN)
            current = chain.joint_vector(*client.latest_joint_state())
            _move(client, builder, chain, to_home, np.linspace(
                chain.forward(current)[0], start, 20), current, stamp=50.0 * cycle)
            marks = client.count("mark_negative")
            rollout = client.execute(plan, stamp=100.0 * cycle, subscribers=3)
            collided.append(rollout.collided)
            # the executor's rollout: the tip along the plan, recorded from joint_states
            assert len(rollout.path.positions) > 20
            assert np.linalg.norm(rollout.path.positions[-1] - plan.positions[-1]) < 2e-3
            if not rollout.collided:
                break
            if cycle == 1:
                assert 0.5 * DEPTH < rollout.depth < 2.0 * DEPTH, rollout.depth
            client.wait(lambda: client.count("mark_negative") > marks, 30, "mark_negative")
            client.wait_negatives(cycle)
            answer = client.retrain()
            assert answer.success, answer.message
            models += 1
            system.processes["trajectory_server"].wait_for(f"model {models} installed", 30)
        assert collided[0], "the first executed plan must hit the pillar"
        assert not collided[-1], f"not clear within {MAX_CYCLES} cycles: {collided}"
    finally:
        if client is not None:
            client.close()
        codes = system.stop()
        system.kill()
    assert codes == {n: 0 for n in NODES}, codes
    for node, output in system.outputs().items():
        assert "Traceback" not in output, f"{node}:\n{output}"
