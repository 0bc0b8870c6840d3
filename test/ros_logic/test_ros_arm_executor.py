"""The arm executor's core without ROS: plans become joint trajectories, joint states a rollout.

The Panda URDF of pybullet_data is the robot description; PyBullet's forward kinematics (the
sim bridge's grasp target) is the independent reference for what the trajectory reaches.
"""
import numpy as np
import pytest
from ros_helpers import cdr_round_trip

from pndmp_ros import conversions as cv
from pndmp_ros._logic.arm import ArmExecutorCore, TipRecorder, chain_from_description
from pndmp_sim_bridge import SimBridgeCore

DOWN = np.array([1.0, 0.0, 0.0, 0.0])        # the grasp target pointing down (x, y, z, w)


@pytest.fixture
def executor(scene, factory, published):
    core = ArmExecutorCore(factory, publish=lambda n, m: published.append((n, m)),
                           base_frame="panda_link0", tip_frame="panda_grasptarget")
    assert core.set_robot_description(scene.urdf_text()) is not None
    return core


def _state(factory, scene, stamp=1.0):
    names, positions, velocities = SimBridgeCore(scene).joint_state()
    return cv.joint_state(factory, names, positions, velocities, stamp=stamp)


def _reach(n=60, duration=2.0):
    t = np.linspace(0.0, duration, n)
    s = t / duration
    u = s**3 * (10 - 15 * s + 6 * s**2)
    p = np.array([0.45, -0.15, 0.35]) + np.outer(u, [0.0, 0.3, -0.05])
    return t, p


def _path(factory, t, p, stamp=200.0, q=DOWN):
    return cv.arrays_to_path(factory, t, p, frame_id="world", stamp=stamp,
                             orientations=np.tile(q, (len(t), 1)))


def test_a_plan_becomes_a_joint_trajectory_that_reaches_it(executor, factory, published,
                                                           scene, typestore):
    scene.reset_robot()
    executor.on_joint_state(_state(factory, scene))
    t, p = _reach()
    msg = executor.on_execute(_path(factory, t, p))
    ((name, trajectory),) = published
    assert name == "joint_trajectory" and msg is trajectory
    trajectory = cdr_round_trip(typestore, trajectory)
    assert list(trajectory.joint_names) == [f"panda_joint{k}" for k in range(1, 8)]
    assert cv.header_to_seconds(trajectory.header) == 200.0          # the execute stamp
    times = np.array([pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec
                      for pt in trajectory.points])
    np.testing.assert_allclose(times, t, atol=2e-9)
    joints = np.array([pt.positions for pt in trajectory.points])
    velocities = np.array([pt.velocities for pt in trajectory.points])
    assert velocities.shape == joints.shape
    # PyBullet puts the grasp target where the plan asked, within 0.1 mm
    bridge = SimBridgeCore(scene)
    outcome = bridge.execute_joints(t, joints)
    assert np.max(np.linalg.norm(outcome.executed_path - p, axis=1)) < 1e-4
    # the velocities are the joint path's derivative (finite differences, inner points)
    fd = np.gradient(joints, t, axis=0)
    assert np.max(np.abs(velocities[2:-2] - fd[2:-2])) < 0.05 * np.max(np.abs(fd)) + 1e-3


def test_an_unreachable_plan_is_refused_and_nothing_is_sent(executor, factory, published, scene,
                                                            caplog):
    scene.reset_robot()
    executor.on_joint_state(_state(factory, scene))
    t, p = _reach()
    p = p.copy()
    p[40:] += [2.0, 0.0, 0.0]                       # 2 m beyond the arm's reach
    with caplog.at_level("WARNING"):
        assert executor.on_execute(_path(factory, t, p)) is None
    assert published == []
    assert "execute refused, nothing sent to the arm: unreachable plan" in caplog.text
    assert "waypoint 40" in caplog.text


@pytest.mark.parametrize("missing", ["description", "joint state"])
def test_without_kinematics_or_state_nothing_is_sent(scene, factory, published, missing,
                                                     caplog):
    core = ArmExecutorCore(factory, publish=lambda n, m: published.append((n, m)),
                           tip_frame="panda_grasptarget")
    if missing == "joint state":
        core.set_robot_description(scene.urdf_text())
    else:
        core.on_joint_state(_state(factory, scene))
    t, p = _reach()
    with caplog.at_level("WARNING"):
        assert core.on_execute(_path(factory, t, p)) is None
    assert published == []
    assert (f"no {'robot_description' if missing == 'description' else 'joint_states'} "
            "received yet") in caplog.text


def test_the_rollout_is_recorded_from_joint_states_with_the_execute_stamp(
        executor, factory, published, scene, typestore):
    scene.reset_robot()
    bridge = SimBridgeCore(scene)
    executor.on_joint_state(_state(factory, scene, stamp=1.0))
    t, p = _reach()
    trajectory = executor.on_execute(_path(factory, t, p, stamp=300.0))
    joints = np.array([pt.positions for pt in trajectory.points])
    published.clear()
    assert executor.on_timer(10.0) is None                      # the recording starts
    for k in range(0, len(t), 3):                               # the arm streams its state
        bridge.set_arm_positions(joints[k])
        executor.on_joint_state(_state(factory, scene, stamp=10.0 + t[k]))
        assert executor.on_timer(10.0 + t[k]) is None
    rollout = executor.on_timer(10.0 + t[-1] + executor.settle_time)
    ((name, msg),) = published
    assert name == "rollouts" and msg is rollout
    back = cv.path_to_arrays(cdr_round_trip(typestore, msg))
    assert back.stamp == 300.0 and back.frame_id == "world"
    assert len(back.positions) == len(range(0, len(t), 3))
    np.testing.assert_allclose(back.positions, p[::3], atol=1e-4)
    assert executor.on_timer(100.0) is None                     # one rollout per execute


def test_the_recorder_needs_every_chain_joint(scene):
    recorder = TipRecorder(chain_from_description(scene.urdf_text(), "panda_link0",
                                                  "panda_grasptarget"))
    recorder.start(0.0)
    with pytest.raises(ValueError, match="missing: panda_joint7"):
        recorder.add([f"panda_joint{k}" for k in range(1, 7)], np.zeros(6), 0.0)


# ---------------------------------------------------------------------- record_demonstration
@pytest.fixture
def recording(store, factory, tmp_path, scene):
    from pndmp_ros._logic import DemoCollectorCore

    c = DemoCollectorCore(store, model_path=tmp_path / "data" / "model.json", factory=factory)
    c.configure_recording(base_frame="panda_link0", tip_frame="panda_grasptarget")
    c.on_robot_description(factory.make("std_msgs/msg/String", data=scene.urdf_text()))
    yield c
    c.shutdown()


def _record(collector, factory, scene, joints, stamps):
    bridge = SimBridgeCore(scene)
    start = collector.handle_record(factory.make("std_srvs/srv/SetBool_Request", data=True))
    assert start.success, start.message
    for q, t in zip(joints, stamps):
        bridge.set_arm_positions(q)
        collector.on_joint_state(_state(factory, scene, stamp=t))
    return collector.handle_record(factory.make("std_srvs/srv/SetBool_Request", data=False))


def test_a_guided_motion_is_stored_as_a_demonstration(recording, factory, scene, store):
    scene.reset_robot()
    q0 = scene.arm_positions()
    joints = q0 + np.outer(np.linspace(0.0, 1.0, 50), [0.5, 0.2, 0.0, -0.3, 0.0, 0.3, 0.0])
    answer = _record(recording, factory, scene, joints, 20.0 + np.linspace(0.0, 2.45, 50))
    assert answer.success, answer.message
    assert "recorded 50 samples over 2.45 s, extent" in answer.message
    (row,) = store.list()
    assert row.source == "operator" and row.label is None
    # the stored poses are PyBullet's grasp target along the motion (independent FK)
    outcome = SimBridgeCore(scene).execute_joints(np.linspace(0, 2.45, 50), joints)
    np.testing.assert_allclose(row.points, outcome.executed_path, atol=1e-6)
    np.testing.assert_allclose(row.times, np.linspace(0.0, 2.45, 50), atol=1e-9)
    assert recording.label(True).ok                        # labelled as any demonstration


@pytest.mark.parametrize("case", ["stop without start", "no joint state", "joints missing",
                                  "does not move"])
def test_bad_recordings_are_refused_and_nothing_is_stored(recording, factory, scene, store,
                                                          case):
    scene.reset_robot()
    q0 = scene.arm_positions()
    request = factory.make("std_srvs/srv/SetBool_Request", data=False)
    if case == "stop without start":
        answer = recording.handle_record(request)
        expected = "stop without start"
    elif case == "no joint state":
        answer = _record(recording, factory, scene, [], [])
        expected = "0 joint state(s) while recording"
    elif case == "joints missing":
        recording.handle_record(factory.make("std_srvs/srv/SetBool_Request", data=True))
        recording.on_joint_state(factory.make(
            "sensor_msgs/msg/JointState", header=cv.make_header(factory, 1.0, ""),
            name=["panda_joint1"], position=factory.float64_seq([0.0]),
            velocity=factory.float64_seq([]), effort=factory.float64_seq([])))
        answer = recording.handle_record(request)
        expected = "missing: panda_joint2"
    else:
        answer = _record(recording, factory, scene, np.tile(q0, (20, 1)),
                         np.linspace(0.0, 1.0, 20))
        expected = "recording refused (20 samples over 1.00 s, extent 0.0 mm)"
    assert not answer.success and expected in answer.message, answer.message
    assert store.counts()["total"] == 0


# ---------------------------------------------------------------------- learned orientation
def _turning_demos(n=80):
    """Three reaches whose tip turns 90 degrees about z while pointing down."""
    from scipy.spatial.transform import Rotation

    demos = []
    for k in range(3):
        t = np.linspace(0.0, 2.0, n)
        s = t / 2.0
        u = s**3 * (10 - 15 * s + 6 * s**2)
        p = np.array([0.45, -0.15, 0.35]) + np.outer(u, [0.0, 0.3, -0.05])
        p[:, 2] += 0.04 * np.sin(np.pi * u) + 0.005 * k
        turn = Rotation.from_rotvec(np.outer((np.pi / 2 + 0.02 * k) * u, [0.0, 0.0, 1.0]))
        rot = turn * Rotation.from_quat(DOWN)
        demos.append((t, p, rot.as_quat()))
    return demos


def test_recorded_orientations_are_learned_and_put_into_the_plans_poses(
        recording, factory, store, scene):
    from pndmp_ros._logic import TrajectoryServerCore

    for k, (t, p, q) in enumerate(_turning_demos()):
        path = cv.PathArrays(positions=p, orientations=q, stamps=10.0 * k + t,
                             frame_id="world", pose_frames=[""] * len(t), stamp=10.0 * k)
        assert recording.add_demonstration(path, with_orientations=True).ok
        assert recording.label(True).ok
    positives, _, _, _ = recording.training_set()
    assert all(len(d) == 3 for d in positives)                 # (times, points, quats)
    assert recording.retrain().ok
    model = recording._trained[0]
    assert model.orientation_ is not None
    server = TrajectoryServerCore(factory, negative_weight=0.0)
    server.set_model(model)
    start, goal = _turning_demos()[0][1][0], _turning_demos()[0][1][-1]
    result = server.plan(start, goal)                          # identity: the demos' mean
    assert result.ok and result.orientation.shape == (len(result.positions), 4)
    np.testing.assert_allclose(np.linalg.norm(result.orientation, axis=1), 1.0, atol=1e-9)
    assert np.all(np.sum(result.orientation[1:] * result.orientation[:-1], axis=1) > 0)
    from pndmp_kinematics import quaternion_angle

    turned = quaternion_angle(result.orientation[0], result.orientation[-1])
    assert abs(np.degrees(turned) - 91.0) < 3.0                # about the demos' 90-92 deg
    assert np.degrees(quaternion_angle(result.orientation[-1], model.orientation_.goal_)) < 0.5
    # a request's own goal orientation is the attractor
    goal_q = np.array([np.sin(np.pi / 8), np.cos(np.pi / 8), 0.0, 0.0])   # down, turned 45
    result = server.plan(start, goal, goal_orientation=goal_q)
    assert np.degrees(quaternion_angle(result.orientation[-1], goal_q)) < 0.5


def test_an_identity_or_zero_request_orientation_means_the_demonstrations_mean():
    from pndmp_ros._logic.trajectory_server import _given

    assert _given(None) is None
    assert _given((0.0, 0.0, 0.0, 1.0)) is None and _given((0.0, 0.0, 0.0, 0.0)) is None
    assert _given((np.nan, 0.0, 0.0, 1.0)) is None
    np.testing.assert_allclose(_given(2 * DOWN), DOWN)


def test_the_still_ends_of_a_recording_are_trimmed(recording, factory, scene, store):
    scene.reset_robot()
    q0 = scene.arm_positions()
    move = q0 + np.outer(np.linspace(0.0, 1.0, 30), [0.5, 0.2, 0.0, -0.3, 0.0, 0.3, 0.0])
    joints = np.vstack([np.tile(move[0], (10, 1)), move, np.tile(move[-1], (12, 1))])
    stamps = 5.0 + 0.02 * np.arange(len(joints))
    answer = _record(recording, factory, scene, joints, stamps)
    # the motion's 30 samples (its first and last are the still poses: one kept at each end)
    assert answer.success and "recorded 30 samples" in answer.message, answer.message
    (row,) = store.list()
    assert len(row.points) == 30 and row.times[0] == 0.0
    np.testing.assert_allclose(row.times[-1], 0.02 * 29, atol=1e-9)
    assert row.stamp == pytest.approx(5.0 + 0.02 * 10)
