"""Tests of pndmp_ros.conversions against the real Jazzy message classes (rosbags)."""
import array
import decimal
import math
import re

import numpy as np
import pytest
from ros_helpers import cdr_round_trip
from hypothesis import example, given, settings
from hypothesis import strategies as st

from pndmp_ros import conversions as cv


def _rotate(q, v):
    return cv._quat_to_matrix(q) @ np.asarray(v, dtype=float)


def test_stamp_round_trip(factory):
    for t in (0.0, 1.5, 1234567.000000001, 1e9 + 0.999999999):
        s = cv.seconds_to_stamp(factory, t)
        assert 0 <= s.nanosec < 1_000_000_000
        assert abs(cv.stamp_to_seconds(s) - t) <= 1e-9 * max(1.0, t) * 2


def test_stamp_rejects_negative_and_nan(factory):
    with pytest.raises(ValueError, match=re.escape("stamp must be a finite time >= 0 s, got "
                                                   "-1.0.")):
        cv.seconds_to_stamp(factory, -1.0)
    with pytest.raises(ValueError, match="stamp must be a finite time"):
        cv.seconds_to_stamp(factory, float("nan"))


def test_path_round_trip_with_cdr(factory, typestore):
    rng = np.random.default_rng(0)
    times = np.linspace(0.0, 2.0, 25)
    positions = rng.normal(size=(25, 3))
    q = cv.yaw_to_quaternion(0.3)
    msg = cv.arrays_to_path(factory, times, positions, frame_id="world", stamp=100.25,
                            orientations=q)
    back = cv.path_to_arrays(cdr_round_trip(typestore, msg))
    np.testing.assert_allclose(back.positions, positions, rtol=0, atol=0)
    np.testing.assert_allclose(back.times, times, atol=2e-9)
    np.testing.assert_allclose(back.orientations, np.tile(q, (25, 1)), atol=0)
    assert back.frame_id == "world" and back.stamp == 100.25
    assert back.pose_frames == ["world"] * 25


def test_path_times_none_when_all_stamps_equal(factory):
    msg = cv.arrays_to_path(factory, np.zeros(4), np.zeros((4, 3)), frame_id="w", stamp=0.0)
    assert cv.path_to_arrays(msg).times is None


def test_path_to_arrays_refuses_huge_path_without_reading_it(factory):
    pose = cv.pose_stamped(factory, [0, 0, 0], frame_id="w", stamp=0.0)

    class Huge:
        header = cv.make_header(factory, 0.0, "w")
        poses = [pose] * 1_000_000

    with pytest.raises(ValueError, match=re.escape("path must have at most 10000 poses, got "
                                                   "1000000.")):
        cv.path_to_arrays(Huge(), max_poses=10000)


def test_arrays_to_path_checks_shape(factory):
    with pytest.raises(ValueError, match=re.escape("positions must have shape (3, 3), got "
                                                   "(3, 2).")):
        cv.arrays_to_path(factory, np.zeros(3), np.zeros((3, 2)), frame_id="w", stamp=0.0)


def test_pose_stamped_round_trip_with_cdr(factory, typestore):
    q = cv.yaw_to_quaternion(-2.0)
    msg = cv.pose_stamped(factory, [0.5, -0.1, 0.2], q, frame_id="world", stamp=7.5)
    pos, quat, frame, stamp = cv.pose_stamped_to_arrays(cdr_round_trip(typestore, msg))
    np.testing.assert_array_equal(pos, [0.5, -0.1, 0.2])
    np.testing.assert_array_equal(quat, q)
    assert (frame, stamp) == ("world", 7.5)
    assert cv.quaternion_to_yaw(quat) == pytest.approx(-2.0, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.floats(-math.pi + 1e-6, math.pi))
def test_yaw_quaternion_inverse(yaw):
    q = cv.yaw_to_quaternion(yaw)
    assert cv.quaternion_to_yaw(q) == pytest.approx(yaw, abs=1e-9)
    # the x axis of the rotation has heading yaw (independent reference: rotation matrix)
    x = _rotate(q, [1, 0, 0])
    np.testing.assert_allclose(x, [math.cos(yaw), math.sin(yaw), 0.0], atol=1e-12)


_FINITE = st.floats(allow_nan=False, allow_infinity=False)


def _unit_exact(v):
    """Reference: ``v / |v|`` in 2000-digit decimal arithmetic (exact for any double)."""
    with decimal.localcontext() as ctx:
        ctx.prec = 2000
        dec = [decimal.Decimal(float(x)) for x in v]
        norm = sum(x * x for x in dec).sqrt()
        return np.array([float(x / norm) for x in dec])


@settings(max_examples=60, deadline=None)
@given(st.tuples(_FINITE, _FINITE, _FINITE).filter(any), st.floats(-2 * math.pi, 2 * math.pi))
@example((-1.0, 0.0, 8.8e-162), 0.0)        # found by hypothesis: subnormal sin^2, norm 0.985
@example((-1.0, 5e-324, 5e-324), 1.0)       # subnormal perpendicular part
@example((1e308, -1e308, 1e308), 0.5)       # squares overflow
@example((5e-324, 0.0, -5e-324), 3.0)       # every component subnormal
def test_quaternion_from_x_axis_is_unit_and_maps_x_to_direction(direction, roll):
    q = cv.quaternion_from_x_axis(direction, roll)
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, rtol=0, atol=1e-12)
    d = _unit_exact(direction)
    R = cv._quat_to_matrix(q)
    np.testing.assert_allclose(R[:, 0], d, rtol=0, atol=1e-9)
    # the zero-roll frame is the shortest arc: its rotation axis is perpendicular to +x
    q0 = cv.quaternion_from_x_axis(direction)
    assert q0[0] == 0.0 and q0[3] >= 0.0
    np.testing.assert_allclose(np.linalg.norm(q0), 1.0, rtol=0, atol=1e-12)
    # roll: the angle about d from the zero-roll y axis to the rolled y axis
    y0, y1 = cv._quat_to_matrix(q0)[:, 1], R[:, 1]
    angle = math.atan2(float(np.dot(np.cross(y0, y1), d)), float(np.dot(y0, y1)))
    assert abs(math.remainder(angle - roll, 2 * math.pi)) < 1e-9


def test_quaternion_from_x_axis_subnormal_example_is_exact_enough():
    """The example hypothesis found: before the fix the quaternion's norm was 0.985."""
    q = cv.quaternion_from_x_axis((-1.0, 0.0, 8.8e-162))
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(_rotate(q, [1, 0, 0]), [-1.0, 0.0, 0.0], atol=1e-15)


def test_quaternion_from_x_axis_antiparallel():
    q = cv.quaternion_from_x_axis([-1.0, 0.0, 0.0])
    np.testing.assert_allclose(_rotate(q, [1, 0, 0]), [-1, 0, 0], atol=1e-12)


def test_quaternion_from_x_axis_rejects_zero():
    with pytest.raises(ValueError, match=re.escape("direction must be a non-zero 3-vector, got "
                                                   "[0.0, 0.0, 0.0].")):
        cv.quaternion_from_x_axis([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=re.escape("direction must be a non-zero 3-vector, got "
                                                   "[1.0, inf, 0.0].")):
        cv.quaternion_from_x_axis([1.0, math.inf, 0.0])
    with pytest.raises(ValueError, match=re.escape("roll must be a finite angle in rad, got "
                                                   "nan.")):
        cv.quaternion_from_x_axis([1.0, 0.0, 0.0], math.nan)


@pytest.mark.parametrize("encoding, shape, dtype", [
    ("rgb8", (6, 5, 3), np.uint8), ("mono8", (6, 5), np.uint8),
    ("32FC1", (6, 5), np.float32), ("16UC1", (4, 3), np.uint16), ("bgra8", (2, 3, 4), np.uint8),
])
def test_image_round_trip_with_cdr(factory, typestore, encoding, shape, dtype):
    rng = np.random.default_rng(1)
    if dtype == np.float32:
        img = rng.uniform(0.1, 3.0, size=shape).astype(dtype)
    else:
        img = rng.integers(0, np.iinfo(dtype).max, size=shape).astype(dtype)
    msg = cv.array_to_image(factory, img, encoding, frame_id="camera", stamp=3.0)
    assert msg.step == shape[1] * (shape[2] if len(shape) == 3 else 1) * img.itemsize
    back = cv.image_to_array(cdr_round_trip(typestore, msg))
    assert back.dtype == dtype
    np.testing.assert_array_equal(back, img)


def test_image_with_row_padding_and_big_endian(factory):
    img = np.arange(12, dtype=np.uint16).reshape(3, 4)
    big = img.astype(">u2").view(np.uint8).reshape(3, 8)
    padded = np.concatenate([big, np.full((3, 4), 255, np.uint8)], axis=1)   # step 12
    msg = factory.make("sensor_msgs/msg/Image", header=cv.make_header(factory, 0.0, "c"),
                       height=3, width=4, encoding="16UC1", is_bigendian=1, step=12,
                       data=padded.reshape(-1))
    np.testing.assert_array_equal(cv.image_to_array(msg), img)


def test_image_accepts_bytes_and_array_buffers():
    class Msg:
        height, width, step, encoding, is_bigendian = 2, 2, 6, "rgb8", 0

    expected = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    for data in (bytes(range(12)), array.array("B", range(12)), list(range(12))):
        m = Msg()
        m.data = data
        np.testing.assert_array_equal(cv.image_to_array(m), expected)


def test_image_errors(factory):
    with pytest.raises(ValueError, match=re.escape("image encoding must be one of")):
        cv.array_to_image(factory, np.zeros((2, 2)), "yuv422", frame_id="c", stamp=0.0)
    with pytest.raises(ValueError, match=re.escape("image for rgb8 must have shape (height, "
                                                   "width, 3), got (2, 2).")):
        cv.array_to_image(factory, np.zeros((2, 2)), "rgb8", frame_id="c", stamp=0.0)
    msg = cv.array_to_image(factory, np.zeros((2, 2, 3), np.uint8), "rgb8", frame_id="c",
                            stamp=0.0)
    msg.height = 3
    with pytest.raises(ValueError, match=re.escape("image data must hold height * step = 3 * "
                                                   "6 bytes with step >= 6, got 12 bytes.")):
        cv.image_to_array(msg)


def test_camera_info_round_trip_with_cdr(factory, typestore):
    class Cam:
        fx, fy, cx, cy, width, height = 500.0, 510.0, 319.5, 239.5, 640, 480

    msg = cv.camera_model_to_info(factory, Cam(), frame_id="camera", stamp=1.0)
    back = cdr_round_trip(typestore, msg)
    assert cv.camera_info_to_intrinsics(back) == {"fx": 500.0, "fy": 510.0, "cx": 319.5,
                                                  "cy": 239.5, "width": 640, "height": 480}
    # the projection matrix maps a camera-frame point like K does (closed form)
    P = np.asarray(back.p).reshape(3, 4)
    X = np.array([0.1, -0.2, 1.5, 1.0])
    u = P @ X
    assert u[0] / u[2] == pytest.approx(500.0 * 0.1 / 1.5 + 319.5)
    assert u[1] / u[2] == pytest.approx(510.0 * -0.2 / 1.5 + 239.5)


@settings(max_examples=25, deadline=None)
@given(st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 1e-2),
       st.floats(0.0, 0.12))
def test_contacts_round_trip(direction, depth):
    from ros_helpers import make_typestore

    ts, aliases = make_typestore()
    factory = cv.MessageFactory.from_typestore(ts, aliases)
    normal = np.asarray(direction) / np.linalg.norm(direction)
    contacts = [{"point": [0.4, 0.1, 0.2], "normal": normal, "depth": depth}]
    msg = cv.contacts_to_path(factory, contacts, frame_id="world", stamp=2.0)
    (back,) = cv.contacts_from_message(cdr_round_trip(ts, msg))
    np.testing.assert_allclose(back["point"], [0.4, 0.1, 0.2])
    np.testing.assert_allclose(back["normal"], normal, atol=1e-9)
    assert back["depth"] == pytest.approx(depth, abs=1e-9)
    assert back["time"] is None                  # no index, no time: a zero pose stamp


@settings(max_examples=25, deadline=None)
@given(st.floats(1e-3, 2e9), st.lists(st.integers(0, 199), min_size=1, max_size=5),
       st.floats(0.001, 0.1))
def test_contact_times_round_trip_as_pose_stamps(stamp, indices, dt):
    """A contact's time from the rollout's first pose travels as the pose stamp minus the
    header's, to the nanosecond (what names the rollout sample at the receiver). A header
    stamp of zero is unset in ROS: with it, a contact at time 0 is read as unknown."""
    from ros_helpers import make_typestore

    ts, aliases = make_typestore()
    factory = cv.MessageFactory.from_typestore(ts, aliases)
    times = 7.0 + dt * np.arange(200)
    contacts = [{"index": i, "point": [0.1 * i, 0, 0], "normal": [0, 1, 0], "depth": 0.01}
                for i in indices]
    msg = cv.contacts_to_path(factory, contacts, frame_id="world", stamp=stamp, times=times)
    back = cv.contacts_from_message(cdr_round_trip(ts, msg))
    tol = 2e-9 + 4 * np.spacing(stamp + times[-1])     # float seconds at this stamp
    for c, i in zip(back, indices):
        assert c["time"] == pytest.approx(times[i] - times[0], abs=tol)
        assert int(np.argmin(np.abs(times - times[0] - c["time"]))) == i


def test_contacts_are_read_from_a_pose_array_too(factory):
    contacts = [{"point": [0.4, 0.1, 0.2], "normal": [0, 0, -1.0], "depth": 0.02, "index": 3}]
    path = cv.contacts_to_path(factory, contacts, frame_id="world", stamp=2.0,
                               times=np.arange(10) * 0.1)
    array = factory.make("geometry_msgs/msg/PoseArray", header=path.header,
                         poses=[p.pose for p in path.poses])
    (from_path,), (from_array,) = cv.contacts_from_message(path), cv.contacts_from_message(array)
    assert from_path["time"] == pytest.approx(0.3) and from_array["time"] is None
    for key in ("point", "normal", "depth"):
        np.testing.assert_allclose(from_array[key], from_path[key])


def test_a_contact_stamped_before_its_header_is_refused(factory):
    msg = cv.contacts_to_path(factory, [{"point": [0, 0, 0], "normal": [1, 0, 0],
                                         "depth": 0.0, "time": 0.5}], frame_id="world",
                              stamp=2.0)
    msg.header.stamp.sec = 3
    with pytest.raises(ValueError, match="before the header stamp"):
        cv.contacts_from_message(msg)


def test_contacts_empty_array_and_depth_clip(factory):
    msg = cv.contacts_to_path(factory, [], frame_id="world", stamp=2.0)
    assert cv.contacts_from_message(msg) == []
    msg = cv.contacts_to_path(factory, [{"point": [0, 0, 0], "normal": [0, 0, -1],
                                         "depth": 1.0}], frame_id="world", stamp=2.0)
    (c,) = cv.contacts_from_message(msg)
    assert c["depth"] == pytest.approx(cv.MAX_CONTACT_DEPTH, rel=1e-9)
    assert cv.MAX_CONTACT_DEPTH > 0.125


def test_joint_state_round_trip_with_cdr(factory, typestore):
    msg = cv.joint_state(factory, ["a", "b"], [0.1, -0.2], [1.0, 2.0], stamp=4.0)
    back = cdr_round_trip(typestore, msg)
    assert list(back.name) == ["a", "b"]
    np.testing.assert_array_equal(back.position, [0.1, -0.2])
    np.testing.assert_array_equal(back.velocity, [1.0, 2.0])


def test_array_sequences_for_rclpy_style_messages():
    f = cv.MessageFactory(lambda name: None, sequences="array")
    seq = f.uint8_seq(np.array([[1, 2], [3, 4]], np.uint8))
    assert isinstance(seq, array.array) and seq.typecode == "B" and list(seq) == [1, 2, 3, 4]
    seq = f.float64_seq([0.5, 1.5])
    assert seq.typecode == "d" and list(seq) == [0.5, 1.5]
    with pytest.raises(ValueError, match=re.escape("sequences must be 'array' or 'numpy', got "
                                                   "'list'.")):
        cv.MessageFactory(lambda name: None, sequences="list")


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.lists(st.floats(min_value=0.0, max_value=4e9, allow_nan=False), min_size=1,
                max_size=20))
def test_vectorised_stamps_equal_seconds_to_stamp(factory, times):
    secs, nanosecs = cv.seconds_to_sec_nanosec(times)
    for t, s, ns in zip(times, secs, nanosecs):
        ref = cv.seconds_to_stamp(factory, t)
        assert (s, ns) == (ref.sec, ref.nanosec)
        assert type(s) is int and type(ns) is int


def test_vectorised_stamps_refuse_the_first_bad_time():
    with pytest.raises(ValueError, match=re.escape("stamp must be a finite time >= 0 s, got "
                                                   "-2.0.")):
        cv.seconds_to_sec_nanosec([1.0, -2.0, float("nan")])


def _reference_path(factory, times, positions, orientations, *, frame_id, stamp):
    """The Path built pose by pose with pose_stamped (what arrays_to_path did before)."""
    poses = [cv.pose_stamped(factory, positions[i], orientations[i], frame_id=frame_id,
                             stamp=stamp + times[i]) for i in range(len(times))]
    return factory.make("nav_msgs/msg/Path", header=cv.make_header(factory, stamp, frame_id),
                        poses=poses)


@pytest.mark.parametrize("per_pose", [False, True])
def test_arrays_to_path_equals_the_pose_by_pose_build(factory, typestore, per_pose):
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.001, 0.02, 40))
    positions = rng.normal(size=(40, 3))
    q = rng.normal(size=(40, 4)) if per_pose else cv.yaw_to_quaternion(0.4)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    msg = cv.arrays_to_path(factory, times, positions, frame_id="world", stamp=1234.5678,
                            orientations=q)
    ref = _reference_path(factory, times, positions, np.broadcast_to(q, (40, 4)),
                          frame_id="world", stamp=1234.5678)
    wire = typestore.serialize_cdr(msg, "nav_msgs/msg/Path")
    assert wire == typestore.serialize_cdr(ref, "nav_msgs/msg/Path")   # byte for byte


def test_arrays_to_path_checks_the_orientations_shape(factory):
    with pytest.raises(ValueError, match=re.escape("orientations must have shape (4,) or "
                                                   "(3, 4), got (2, 4).")):
        cv.arrays_to_path(factory, np.zeros(3), np.zeros((3, 3)), frame_id="w", stamp=0.0,
                          orientations=np.zeros((2, 4)))
