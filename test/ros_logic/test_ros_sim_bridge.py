"""Tests of the sim bridge's and the bottle detector's plain classes (PyBullet, no ROS)."""
import numpy as np
import pytest
from ros_helpers import cdr_round_trip, path_msg

from pndmp_perception import BottleDetector
from pndmp_ros import conversions as cv
from pndmp_ros._logic import BottleDetectorCore, SimBridgeNodeCore
from pndmp_ros._logic.bottle_detector import check_pose_matrix
from pndmp_ros.parameters import SIM_CAMERA_POSE
from pndmp_sim_bridge import SimBridgeCore


@pytest.fixture
def bridge(scene, factory, published):
    return SimBridgeNodeCore(SimBridgeCore(scene), factory,
                             publish=lambda name, msg: published.append((name, msg)),
                             auto_mark_collisions=True)


def _line(a, b, n=40):
    return np.linspace(0.0, 2.0, n), np.linspace(a, b, n)


def test_free_rollout_publishes_contacts_collided_rollout_in_order(bridge, factory, published,
                                                                   scene, typestore):
    t, p = _line([0.40, -0.20, 0.40], [0.40, 0.20, 0.40])
    scene.reset_robot()
    outcome = bridge.on_execute(path_msg(factory, t, p, stamp=50.0))
    assert outcome.success
    assert [name for name, _ in published] == ["rollout_contacts", "rollout_collided",
                                               "rollouts"]
    contacts, collided, rollout = (cdr_round_trip(typestore, m) for _, m in published)
    assert len(contacts.poses) == 0 and collided.data is False
    back = cv.path_to_arrays(rollout)
    assert back.stamp == 50.0 and contacts.header.stamp.sec == 50
    np.testing.assert_allclose(back.times, t, atol=2e-9)
    np.testing.assert_allclose(back.positions, outcome.executed_path)


def test_collided_rollout_is_auto_marked(bridge, factory, published, scene):
    cfg = scene.config
    x = cfg.cell_center(4)[0]
    y_wall = cfg.box_center[1] + cfg.cell_size / 2
    z = cfg.wall_height - 0.03
    t, p = _line([x, y_wall - 0.1, z], [x, y_wall + 0.1, z])
    scene.reset_robot()
    outcome = bridge.on_execute(path_msg(factory, t, p, stamp=60.0))
    assert not outcome.success
    names = [name for name, _ in published]
    assert names == ["rollout_contacts", "rollout_collided", "rollouts", "mark_negative"]
    decoded = cv.contacts_from_message(published[0][1])
    assert len(decoded) == len(outcome.contacts)
    for got, c in zip(decoded, outcome.contacts):
        # the pose stamp names the waypoint: its time from the rollout's first pose
        assert got["time"] == pytest.approx(t[c.index] - t[0], abs=1e-6)
        np.testing.assert_allclose(got["point"], c.point)
        np.testing.assert_allclose(got["normal"], c.normal, atol=1e-9)
        assert got["depth"] == pytest.approx(min(c.depth, cv.MAX_CONTACT_DEPTH), abs=1e-9)


@pytest.mark.parametrize("kind", ["empty", "one pose", "nan", "wrong frame", "decreasing"])
def test_bad_execute_paths_play_nothing(bridge, factory, published, kind, caplog):
    t, p = _line([0.4, -0.2, 0.4], [0.4, 0.2, 0.4])
    frame = "world"
    if kind == "empty":
        t, p = t[:0], p[:0]
    elif kind == "one pose":
        t, p = t[:1], p[:1]
    elif kind == "nan":
        p = p.copy()
        p[3, 0] = np.nan
    elif kind == "wrong frame":
        frame = "map"
    else:
        t = t[::-1].copy()
    with caplog.at_level("WARNING"):
        assert bridge.on_execute(path_msg(factory, t, p, frame_id=frame)) is None
    assert published == []
    assert "execute refused, nothing played" in caplog.text


def test_camera_timer_publishes_frames_with_one_stamp(bridge, published, typestore):
    camera = bridge.on_camera_timer(7.25)
    names = [n for n, _ in published]
    assert names == ["camera/image_raw", "camera/depth", "camera/camera_info"]
    rgb, depth, info = (cdr_round_trip(typestore, m) for _, m in published)
    assert {cv.header_to_seconds(m.header) for m in (rgb, depth, info)} == {7.25}
    assert rgb.encoding == "rgb8" and depth.encoding == "32FC1"
    assert cv.image_to_array(rgb).shape == (camera.height, camera.width, 3)
    assert cv.camera_info_to_intrinsics(info)["fx"] == pytest.approx(camera.fx)
    published.clear()
    bridge.on_joint_state_timer(7.5)
    ((name, joints),) = published
    joints = cdr_round_trip(typestore, joints)
    assert name == "joint_states" and cv.header_to_seconds(joints.header) == 7.5
    assert len(joints.name) == 9


@pytest.fixture
def detector(factory, published):
    return BottleDetectorCore(BottleDetector(), factory,
                              publish=lambda name, msg: published.append((name, msg)),
                              world_from_camera=SIM_CAMERA_POSE)


def test_detector_pairs_frames_by_stamp_and_publishes_once(bridge, detector, published,
                                                           scene):
    bridge.on_camera_timer(3.0)
    rgb, depth, info = (m for _, m in published[:3])
    del published[:]
    assert detector.on_camera_info(info) is None          # nothing to pair yet
    assert detector.on_image(rgb) is None
    detection = detector.on_depth(depth)
    assert detection.found
    (name, pose), = published
    assert name == "bottle_pose"
    position, _, frame, stamp = cv.pose_stamped_to_arrays(pose)
    np.testing.assert_allclose(position, scene.cap_top_center(), atol=0.003)
    assert (frame, stamp) == ("world", 3.0)
    assert detector.on_camera_info(info) is None           # the same pair is not redone
    assert len(published) == 1


def test_detector_refuses_bad_frames_and_keeps_going(detector, factory, published, caplog):
    info = cv.camera_model_to_info(factory, type("C", (), {"fx": 100.0, "fy": 100.0,
                                                           "cx": 2.0, "cy": 2.0, "width": 4,
                                                           "height": 4})(),
                                   frame_id="c", stamp=0.0)
    rgb = cv.array_to_image(factory, np.zeros((4, 4, 3), np.uint8), "rgb8", frame_id="c",
                            stamp=1.0)
    depth = cv.array_to_image(factory, np.zeros((5, 4), np.float32), "32FC1", frame_id="c",
                              stamp=1.0)
    detector.on_camera_info(info)
    detector.on_image(rgb)
    with caplog.at_level("WARNING"):
        assert detector.on_depth(depth) is None
    assert "camera frame refused: image and depth must be (H, W, 3) and (H, W)" in caplog.text
    mono = cv.array_to_image(factory, np.zeros((4, 4), np.uint8), "mono8", frame_id="c",
                             stamp=2.0)
    depth2 = cv.array_to_image(factory, np.zeros((4, 4), np.float32), "32FC1", frame_id="c",
                               stamp=2.0)
    detector.on_image(mono)
    assert detector.on_depth(depth2) is None
    assert published == []


@pytest.mark.parametrize("values, message", [
    (list(range(15)), "camera_pose must have 16 values (a row-major 4 x 4), got 15."),
    ([2.0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
     "camera_pose must be a rigid transform"),
])
def test_camera_pose_checks(values, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        check_pose_matrix(values)


def _joint_trajectory(factory, names, times, joints, stamp=50.0):
    """A trajectory_msgs/JointTrajectory (the Jazzy type) of ``joints`` (n, len(names))."""
    points = []
    for t, q in zip(times, joints):
        (sec,), (nanosec,) = cv.seconds_to_sec_nanosec([t])
        points.append(factory.make(
            "trajectory_msgs/msg/JointTrajectoryPoint", positions=factory.float64_seq(q),
            velocities=factory.float64_seq([]), accelerations=factory.float64_seq([]),
            effort=factory.float64_seq([]),
            time_from_start=factory.make("builtin_interfaces/msg/Duration", sec=sec,
                                         nanosec=nanosec)))
    return factory.make("trajectory_msgs/msg/JointTrajectory",
                        header=cv.make_header(factory, stamp, "world"),
                        joint_names=list(names), points=points)


def test_a_joint_trajectory_is_played_in_real_time_then_reported(bridge, factory, published,
                                                                 typestore):
    scene = bridge.bridge.scene
    scene.reset_robot()
    start = scene.arm_positions()
    times = np.linspace(0.0, 1.0, 11)
    joints = np.tile(start, (11, 1))
    joints[:, 0] += np.linspace(0.0, 0.4, 11)              # a clear swing of the base joint
    names = list(reversed(bridge.arm_joint_names))         # any order, by name
    msg = _joint_trajectory(factory, names, times, joints[:, ::-1])
    outcome = bridge.on_joint_trajectory(cdr_round_trip(typestore, msg))
    assert outcome is not None and outcome.success
    np.testing.assert_allclose(scene.arm_positions(), start, atol=1e-9)   # not moved yet
    assert published == []
    seen = []
    for now in (100.0, 100.5, 101.0):                       # ticks: start, middle, end
        published.clear()
        ended = bridge.on_joint_state_timer(now)
        seen.append([cdr_round_trip(typestore, m) for _, m in published])
    first, middle, last = seen
    assert [m.name[0] for m in first[:1]] == ["panda_joint1"]
    assert first[0].position[0] == pytest.approx(joints[0, 0], abs=1e-9)
    assert middle[0].position[0] == pytest.approx(joints[5, 0], abs=1e-9)
    assert middle[0].velocity[0] == pytest.approx(0.4, rel=1e-6)
    assert ended is outcome                                  # reported at the last tick
    kinds = [type(m).__name__ for m in last]
    assert len(last) == 3 and not last[1].data              # contacts, collided=False, joints
    assert cv.header_to_seconds(last[0].header) == 50.0      # the trajectory's stamp
    assert last[2].position[0] == pytest.approx(joints[-1, 0], abs=1e-9), kinds


@pytest.mark.parametrize("kind", ["missing joint", "no point", "times back", "short point"])
def test_bad_joint_trajectories_play_nothing(bridge, factory, published, kind, caplog):
    names = list(bridge.arm_joint_names)
    times, joints = np.array([0.0, 0.5]), np.zeros((2, 7))
    if kind == "missing joint":
        names, joints = names[:6], joints[:, :6]
    elif kind == "no point":
        times, joints = times[:0], joints[:0]
    elif kind == "times back":
        times = np.array([0.5, 0.5])
    msg = _joint_trajectory(factory, names, times, joints)
    if kind == "short point":
        msg.points[1].positions = factory.float64_seq([0.0] * 3)
    with caplog.at_level("WARNING"):
        assert bridge.on_joint_trajectory(msg) is None
    assert "joint_trajectory refused, nothing played" in caplog.text
    published.clear()
    bridge.on_joint_state_timer(1.0)
    assert [n for n, _ in published] == ["joint_states"]


def test_robot_description_is_the_panda_urdf(bridge, published):
    assert bridge.publish_robot_description() > 1000
    ((name, msg),) = published
    assert name == "robot_description" and "<robot" in msg.data and "panda_joint7" in msg.data
