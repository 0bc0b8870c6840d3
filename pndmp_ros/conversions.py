"""Message <-> numpy conversions, duck-typed on field names.

Nothing here imports rclpy or a message package: messages are *read* through their field
names (so an rclpy message, a ``rosbags`` Jazzy dataclass or any object with the same fields
works), and *built* through a :class:`MessageFactory` that looks classes up by their ROS type
name (``"nav_msgs/msg/Path"``). The nodes make the factory from rclpy
(:func:`pndmp_ros._node.rclpy_factory`); tests make it from the ``rosbags`` typestore
(:meth:`MessageFactory.from_typestore`). Messages are always built with every field given,
which both kinds of class accept. A Path is built through :meth:`MessageFactory.build_path`,
which the rclpy factory overrides with a fast path (fields assigned on default-constructed
messages); the stamps and values it gets are computed once, vectorised, for every pose.

Conventions
-----------
- Times are float seconds; a ``builtin_interfaces/Time`` is ``sec + nanosec * 1e-9``.
- Quaternions are ``(x, y, z, w)``.
- ``rollout_contacts`` (nav_msgs/Path): one stamped pose per contact. ``position`` is the
  contact point on the robot side; the pose's x axis is the contact normal (from the robot
  into the obstacle, so rviz draws it as an arrow along the normal); the roll about that axis
  carries the penetration depth, ``roll = depth / CONTACT_DEPTH_PER_RADIAN`` (0.02 m per
  radian; depths up to ``MAX_CONTACT_DEPTH`` = 0.1256 m are carried). A pose's stamp is the
  Path header's stamp plus the contact's time from the rollout's first pose, which names the
  rollout sample the tip was at (the contact point, on the open hand, can be 10 cm from it); a
  zero stamp means the time is unknown, and the receiver then takes the rollout sample nearest
  to the point. A ``geometry_msgs/PoseArray`` in the same encoding is read too (no times).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MessageFactory", "PathArrays", "CONTACT_DEPTH_PER_RADIAN", "MAX_CONTACT_DEPTH",
    "stamp_to_seconds", "seconds_to_stamp", "seconds_to_sec_nanosec", "make_header",
    "header_to_seconds",
    "path_to_arrays", "arrays_to_path", "pose_stamped", "pose_stamped_to_arrays",
    "yaw_to_quaternion", "quaternion_to_yaw", "quaternion_from_x_axis",
    "image_to_array", "array_to_image", "camera_info_to_intrinsics", "camera_model_to_info",
    "camera_model_from_info", "contacts_to_path", "contacts_from_message",
    "joint_state", "IMAGE_ENCODINGS",
]

CONTACT_DEPTH_PER_RADIAN = 0.02   # m of penetration depth per radian of roll
_MAX_CONTACT_ROLL = 2.0 * math.pi - 1e-3   # below a full turn, so that 0 and max differ
MAX_CONTACT_DEPTH = _MAX_CONTACT_ROLL * CONTACT_DEPTH_PER_RADIAN   # 0.1256 m

# encoding -> (dtype, channels)
IMAGE_ENCODINGS = {
    "rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3), "rgba8": (np.uint8, 4),
    "bgra8": (np.uint8, 4), "mono8": (np.uint8, 1), "mono16": (np.uint16, 1),
    "16UC1": (np.uint16, 1), "32FC1": (np.float32, 1),
}


class MessageFactory:
    """Builds ROS messages by type name.

    Parameters
    ----------
    lookup : callable
        ``lookup("nav_msgs/msg/Path") -> class``; service parts are named
        ``"nav_msgs/srv/GetPlan_Request"`` / ``"..._Response"``.
    sequences : {"array", "numpy"}, default="array"
        How to pass variable-length numeric sequences (``uint8[]``, ``float64[]``): rclpy
        messages take ``array.array`` (its fast path), rosbags dataclasses take numpy arrays.
    """

    def __init__(self, lookup, *, sequences="array"):
        if sequences not in ("array", "numpy"):
            raise ValueError(f"sequences must be 'array' or 'numpy', got {sequences!r}.")
        self._lookup = lookup
        self._cache = {}
        self.sequences = sequences

    @classmethod
    def from_typestore(cls, typestore, aliases=None):
        """Make a factory over a ``rosbags`` typestore (e.g. ``Stores.ROS2_JAZZY``)."""
        aliases = dict(aliases or {})

        def lookup(name):
            return typestore.types[aliases.get(name, name)]

        return cls(lookup, sequences="numpy")

    def cls(self, name, /):
        """Return the class of message type ``name``."""
        c = self._cache.get(name)
        if c is None:
            c = self._cache[name] = self._lookup(name)
        return c

    def make(self, type_name, /, **fields):
        """Make an instance of ``type_name`` with ``fields`` (give every field)."""
        return self.cls(type_name)(**fields)

    def _seq(self, a, dtype, typecode):
        """Make a sequence field value: a flat numpy array, or an ``array.array`` (rclpy's)."""
        a = np.ascontiguousarray(a, dtype=dtype).reshape(-1)
        if self.sequences == "numpy":
            return a
        import array

        out = array.array(typecode)
        out.frombytes(a.tobytes())
        return out

    def uint8_seq(self, a):
        """Make a ``uint8[]`` field value from an array (any shape, made contiguous)."""
        return self._seq(a, np.uint8, "B")

    def float64_seq(self, a):
        """Make a ``float64[]`` field value from a 1-D array."""
        return self._seq(a, np.float64, "d")

    def float64_fixed(self, a, size):
        """Make a fixed-size ``float64[size]`` field value (numpy for both kinds)."""
        a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1)
        if a.shape != (size,):
            raise ValueError(f"array field must have {size} values, got {a.shape[0]}.")
        return a

    def build_path(self, frame_id, header_stamp, secs, nanosecs, positions, orientations):
        """Build a ``nav_msgs/Path`` from per-pose values, one :meth:`make` per message.

        Parameters
        ----------
        frame_id : str
            Frame of the Path header and of every pose.
        header_stamp : (int, int)
            The Path header's ``(sec, nanosec)``.
        secs, nanosecs : list of int of length n_poses
            Each pose's stamp.
        positions : list of n_poses [x, y, z]
            Metres, Python floats.
        orientations : iterable of n_poses [x, y, z, w]
            Python floats.
        """
        make = self.make
        poses = [make("geometry_msgs/msg/PoseStamped",
                      header=make("std_msgs/msg/Header",
                                  stamp=make("builtin_interfaces/msg/Time", sec=s, nanosec=ns),
                                  frame_id=frame_id),
                      pose=make("geometry_msgs/msg/Pose",
                                position=make("geometry_msgs/msg/Point", x=p[0], y=p[1],
                                              z=p[2]),
                                orientation=make("geometry_msgs/msg/Quaternion", x=q[0],
                                                 y=q[1], z=q[2], w=q[3])))
                 for s, ns, p, q in zip(secs, nanosecs, positions, orientations)]
        stamp = make("builtin_interfaces/msg/Time", sec=header_stamp[0],
                     nanosec=header_stamp[1])
        return make("nav_msgs/msg/Path",
                    header=make("std_msgs/msg/Header", stamp=stamp, frame_id=frame_id),
                    poses=poses)


# --------------------------------------------------------------------------- time, header

def stamp_to_seconds(stamp):
    """``builtin_interfaces/Time`` -> float seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def seconds_to_stamp(factory, t):
    """Float seconds (>= 0) -> ``builtin_interfaces/Time``."""
    t = float(t)
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"stamp must be a finite time >= 0 s, got {t!r}.")
    sec = int(math.floor(t))
    nanosec = int(round((t - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return factory.make("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec)


def seconds_to_sec_nanosec(t):
    """Float seconds (>= 0) -> ``(secs, nanosecs)``, lists of int, as :func:`seconds_to_stamp`.

    Vectorised: element ``i`` equals ``seconds_to_stamp(factory, t[i])``'s fields.

    Parameters
    ----------
    t : array-like of shape (n,)
        Seconds.

    Raises
    ------
    ValueError
        When a time is negative, NaN or infinite (the first one is named).
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    bad = ~np.isfinite(t) | (t < 0)
    if bad.any():
        raise ValueError(f"stamp must be a finite time >= 0 s, got {float(t[bad][0])!r}.")
    sec = np.floor(t)
    nanosec = np.round((t - sec) * 1e9)     # round half to even, as Python's round
    carry = nanosec >= 1e9
    sec[carry] += 1
    nanosec[carry] -= 1e9
    return sec.astype(np.int64).tolist(), nanosec.astype(np.int64).tolist()


def make_header(factory, stamp, frame_id):
    """``std_msgs/Header`` with ``stamp`` seconds and ``frame_id``."""
    return factory.make("std_msgs/msg/Header", stamp=seconds_to_stamp(factory, stamp),
                        frame_id=str(frame_id))


def header_to_seconds(header):
    """Stamp of a header, float seconds."""
    return stamp_to_seconds(header.stamp)


# --------------------------------------------------------------------------- poses, paths

def yaw_to_quaternion(yaw):
    """Quaternion (x, y, z, w) of a rotation by ``yaw`` radians about +z."""
    half = 0.5 * float(yaw)
    return np.array([0.0, 0.0, math.sin(half), math.cos(half)])


def quaternion_to_yaw(q):
    """Yaw (rad, in (-pi, pi]) of quaternion (x, y, z, w): the heading of its x axis."""
    x, y, z, w = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _quat_multiply(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz])


def _quat_to_matrix(q):
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_x_axis(direction, roll=0.0):
    """Return the unit quaternion with x axis ``direction``, rolled by ``roll`` rad about it.

    The zero-roll rotation is the shortest arc from +x to ``direction``. Any finite non-zero
    ``direction`` works, subnormal and huge components included: it is scaled by its largest
    component before it is normalised, and the arc's angle and axis come from ``atan2`` and
    ``hypot`` rather than from squared components (which underflow).

    Parameters
    ----------
    direction : array-like of shape (3,)
        The x axis of the rotated frame; need not be a unit vector.
    roll : float, default=0.0
        Rotation about ``direction``, in radians.

    Returns
    -------
    ndarray of shape (4,)
        The quaternion ``(x, y, z, w)``, unit norm to rounding.

    Raises
    ------
    ValueError
        If ``direction`` is not a finite non-zero 3-vector, or ``roll`` is not finite.
    """
    d = np.asarray(direction, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.any(d):
        raise ValueError(f"direction must be a non-zero 3-vector, got {d.tolist()}.")
    roll = float(roll)
    if not math.isfinite(roll):
        raise ValueError(f"roll must be a finite angle in rad, got {roll!r}.")
    d = d / np.max(np.abs(d))            # largest component +-1: no overflow or underflow below
    d = d / math.hypot(*d)
    sin_angle = math.hypot(float(d[1]), float(d[2]))    # |x cross d|
    if sin_angle == 0.0:
        # along +x: identity; along -x: the half turn about +z (any perpendicular axis works)
        base = (0.0, 0.0, 0.0, 1.0) if d[0] > 0 else (0.0, 0.0, 1.0, 0.0)
    else:
        half_angle = 0.5 * math.atan2(sin_angle, float(d[0]))
        # unit axis (0, -d_z, d_y) / |.|, rescaled first: sin_angle may be subnormal
        ay, az = -float(d[2]), float(d[1])
        big = max(abs(ay), abs(az))
        ay, az = ay / big, az / big
        norm = math.hypot(ay, az)
        s = math.sin(half_angle) / norm
        base = (0.0, ay * s, az * s, math.cos(half_angle))
    half = 0.5 * roll
    spin = (math.sin(half), 0.0, 0.0, math.cos(half))   # about the local x
    return _quat_multiply(base, spin)


@dataclass
class PathArrays:
    """A nav_msgs/Path as arrays.

    Attributes
    ----------
    positions : ndarray of shape (n_poses, 3)
        Metres.
    orientations : ndarray of shape (n_poses, 4)
        Quaternions (x, y, z, w).
    stamps : ndarray of shape (n_poses,)
        Pose header stamps, seconds.
    frame_id : str
        The Path header's frame.
    pose_frames : list of str
        Each pose's frame (often empty).
    stamp : float
        The Path header's stamp, seconds.
    """

    positions: np.ndarray
    orientations: np.ndarray
    stamps: np.ndarray
    frame_id: str
    pose_frames: list
    stamp: float

    @property
    def times(self):
        """Return the times from the first pose (s), or None when all poses share one stamp."""
        if len(self.stamps) == 0 or np.all(self.stamps == self.stamps[0]):
            return None
        return self.stamps - self.stamps[0]


def path_to_arrays(msg, *, max_poses=None):
    """``nav_msgs/Path`` -> :class:`PathArrays`.

    Parameters
    ----------
    msg : Path-like
        Anything with ``header`` and ``poses`` (PoseStamped-like).
    max_poses : int or None
        Refuse larger paths *before* reading them (a million poses would otherwise be read
        one Python object at a time).

    Raises
    ------
    ValueError
        When the path has more than ``max_poses`` poses.
    """
    poses = msg.poses
    n = len(poses)
    if max_poses is not None and n > max_poses:
        raise ValueError(f"path must have at most {max_poses} poses, got {n}.")
    values = np.empty((n, 8))
    frames = []
    for i, ps in enumerate(poses):
        p, q = ps.pose.position, ps.pose.orientation
        st = ps.header.stamp
        values[i] = (p.x, p.y, p.z, q.x, q.y, q.z, q.w, st.sec + 1e-9 * st.nanosec)
        frames.append(ps.header.frame_id)
    return PathArrays(positions=values[:, :3].copy(), orientations=values[:, 3:7].copy(),
                      stamps=values[:, 7].copy(), frame_id=str(msg.header.frame_id),
                      pose_frames=frames, stamp=header_to_seconds(msg.header))


def _pose(factory, position, orientation):
    p = [float(v) for v in position]
    q = [float(v) for v in orientation]
    return factory.make(
        "geometry_msgs/msg/Pose",
        position=factory.make("geometry_msgs/msg/Point", x=p[0], y=p[1], z=p[2]),
        orientation=factory.make("geometry_msgs/msg/Quaternion", x=q[0], y=q[1], z=q[2],
                                 w=q[3]))


def pose_stamped(factory, position, orientation=(0.0, 0.0, 0.0, 1.0), *, frame_id, stamp):
    """``geometry_msgs/PoseStamped`` from a position (3,) and a quaternion (4,)."""
    return factory.make("geometry_msgs/msg/PoseStamped",
                        header=make_header(factory, stamp, frame_id),
                        pose=_pose(factory, position, orientation))


def pose_stamped_to_arrays(msg):
    """``geometry_msgs/PoseStamped`` -> ``(position (3,), quaternion (4,), frame_id, stamp)``."""
    p, q = msg.pose.position, msg.pose.orientation
    return (np.array([p.x, p.y, p.z], dtype=float), np.array([q.x, q.y, q.z, q.w], dtype=float),
            str(msg.header.frame_id), header_to_seconds(msg.header))


def arrays_to_path(factory, times, positions, *, frame_id, stamp, orientations=None,
                   pose_base=None):
    """Arrays -> ``nav_msgs/Path`` whose pose stamps are ``pose_base + times``.

    Parameters
    ----------
    times : array-like of shape (n_poses,)
        Seconds from ``stamp``.
    positions : array-like of shape (n_poses, 3)
        Metres.
    frame_id : str
    stamp : float
        Seconds; the Path header's stamp.
    orientations : array-like of shape (4,) or (n_poses, 4), optional
        Quaternions (x, y, z, w); identity by default.
    pose_base : float, optional
        Seconds to which ``times`` are added for the pose stamps; ``stamp`` by default.
    """
    times = np.asarray(times, dtype=float).reshape(-1)
    positions = np.asarray(positions, dtype=float)
    n = len(times)
    if positions.shape != (n, 3):
        raise ValueError(f"positions must have shape ({n}, 3), got {positions.shape}.")
    if orientations is None:
        orientations = np.array([0.0, 0.0, 0.0, 1.0])
    orientations = np.asarray(orientations, dtype=float)
    if orientations.shape == (4,):
        quaternions = itertools.repeat(orientations.tolist(), n)
    elif orientations.shape == (n, 4):
        quaternions = orientations.tolist()
    else:
        raise ValueError(f"orientations must have shape (4,) or ({n}, 4), got "
                         f"{orientations.shape}.")
    base = stamp if pose_base is None else pose_base
    secs, nanosecs = seconds_to_sec_nanosec(base + times)
    header_sec, header_nanosec = seconds_to_sec_nanosec([stamp])
    return factory.build_path(str(frame_id), (header_sec[0], header_nanosec[0]), secs,
                              nanosecs, positions.tolist(), quaternions)


# --------------------------------------------------------------------------- images

def _buffer(data):
    """Return a numpy view of a message's byte buffer (bytes, array.array, numpy, list)."""
    if isinstance(data, np.ndarray):
        return data.astype(np.uint8, copy=False).reshape(-1)
    try:
        return np.frombuffer(memoryview(data).cast("B"), dtype=np.uint8)
    except TypeError:
        return np.asarray(data, dtype=np.uint8)


def image_to_array(msg):
    """``sensor_msgs/Image`` -> ndarray of shape (height, width) or (height, width, channels).

    Supports the encodings in :data:`IMAGE_ENCODINGS`; honours ``step`` (row padding) and
    ``is_bigendian``. The result is a new array.
    """
    enc = str(msg.encoding)
    if enc not in IMAGE_ENCODINGS:
        raise ValueError(f"image encoding must be one of {', '.join(IMAGE_ENCODINGS)}, got "
                         f"{enc!r}.")
    dtype, channels = IMAGE_ENCODINGS[enc]
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    itemsize = np.dtype(dtype).itemsize
    row = w * channels * itemsize
    buf = _buffer(msg.data)
    if step < row or buf.size < h * step:
        raise ValueError(f"image data must hold height * step = {h} * {step} bytes with "
                         f"step >= {row}, got {buf.size} bytes.")
    rows = buf[: h * step].reshape(h, step)[:, :row]
    order = ">" if int(msg.is_bigendian) else "<"
    arr = np.ascontiguousarray(rows).view(np.dtype(dtype).newbyteorder(order))
    arr = arr.reshape((h, w, channels) if channels > 1 else (h, w))
    return arr.astype(np.dtype(dtype).newbyteorder("="), copy=True)


def array_to_image(factory, array, encoding, *, frame_id, stamp):
    """Convert an ndarray to ``sensor_msgs/Image`` (little-endian, no row padding)."""
    if encoding not in IMAGE_ENCODINGS:
        raise ValueError(f"image encoding must be one of {', '.join(IMAGE_ENCODINGS)}, got "
                         f"{encoding!r}.")
    dtype, channels = IMAGE_ENCODINGS[encoding]
    arr = np.asarray(array)
    expected = 2 if channels == 1 else 3
    if arr.ndim != expected or (channels > 1 and arr.shape[2] != channels):
        raise ValueError(f"image for {encoding} must have shape (height, width"
                         f"{'' if channels == 1 else f', {channels}'}), got {arr.shape}.")
    arr = np.ascontiguousarray(arr, dtype=np.dtype(dtype).newbyteorder("<"))
    h, w = arr.shape[:2]
    return factory.make("sensor_msgs/msg/Image", header=make_header(factory, stamp, frame_id),
                        height=int(h), width=int(w), encoding=encoding, is_bigendian=0,
                        step=int(w * channels * arr.itemsize),
                        data=factory.uint8_seq(arr.view(np.uint8)))


# --------------------------------------------------------------------------- camera

def camera_info_to_intrinsics(msg):
    """``sensor_msgs/CameraInfo`` -> dict ``fx, fy, cx, cy, width, height`` (pixels)."""
    k = np.asarray(msg.k, dtype=float).reshape(3, 3)
    return {"fx": float(k[0, 0]), "fy": float(k[1, 1]), "cx": float(k[0, 2]),
            "cy": float(k[1, 2]), "width": int(msg.width), "height": int(msg.height)}


def camera_model_from_info(msg, world_from_camera):
    """Make a :class:`pndmp_perception.CameraModel` from CameraInfo and the camera pose."""
    from pndmp_perception import CameraModel

    return CameraModel(world_from_camera=np.asarray(world_from_camera, dtype=float),
                       **camera_info_to_intrinsics(msg))


def camera_model_to_info(factory, camera, *, frame_id, stamp):
    """``sensor_msgs/CameraInfo`` (plumb-bob, no distortion) of a pinhole camera model.

    ``camera`` is anything with ``fx, fy, cx, cy, width, height``.
    """
    fx, fy, cx, cy = (float(camera.fx), float(camera.fy), float(camera.cx), float(camera.cy))
    k = np.array([fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
    p = np.array([fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0])
    roi = factory.make("sensor_msgs/msg/RegionOfInterest", x_offset=0, y_offset=0, height=0,
                       width=0, do_rectify=False)
    return factory.make(
        "sensor_msgs/msg/CameraInfo", header=make_header(factory, stamp, frame_id),
        height=int(camera.height), width=int(camera.width), distortion_model="plumb_bob",
        d=factory.float64_seq(np.zeros(5)), k=factory.float64_fixed(k, 9),
        r=factory.float64_fixed(np.eye(3).reshape(-1), 9), p=factory.float64_fixed(p, 12),
        binning_x=0, binning_y=0, roi=roi)


# --------------------------------------------------------------------------- contacts

def contacts_to_path(factory, contacts, *, frame_id, stamp, times=None):
    """Contacts -> ``nav_msgs/Path`` (see the module docstring for the encoding).

    Parameters
    ----------
    contacts : iterable of objects or dicts
        Each with ``point`` (3,), ``normal`` (3,), ``depth`` (m, >= 0; clipped to
        :data:`MAX_CONTACT_DEPTH`) and ``index`` (the rollout sample) or ``time``.
    frame_id : str
    stamp : float
        The header stamp (the ``execute`` stamp the rollout answers), s.
    times : array-like of shape (n_samples,), optional
        The rollout's sample times, s; a contact's time is ``times[index] - times[0]``. A
        contact's own ``time`` (s from the rollout's first pose) comes first; with neither,
        the pose stamp is zero (unknown).
    """
    times = None if times is None else np.asarray(times, dtype=float).reshape(-1)
    offsets, positions, quaternions = [], [], []
    for c in contacts:
        get = c.get if isinstance(c, dict) else lambda k, d=None, c=c: getattr(c, k, d)
        depth = max(0.0, float(get("depth")))
        roll = min(depth / CONTACT_DEPTH_PER_RADIAN, _MAX_CONTACT_ROLL)
        time, index = get("time", None), get("index", None)
        if time is None and times is not None and index is not None \
                and 0 <= int(index) < len(times):
            time = times[int(index)] - times[0]
        offsets.append(np.nan if time is None else max(0.0, float(time)))
        positions.append(np.asarray(get("point"), dtype=float).tolist())
        quaternions.append(quaternion_from_x_axis(get("normal"), roll).tolist())
    offsets = np.asarray(offsets, dtype=float)
    pose_stamps = np.where(np.isnan(offsets), 0.0, float(stamp) + np.nan_to_num(offsets))
    secs, nanosecs = seconds_to_sec_nanosec(pose_stamps)
    header_sec, header_nanosec = seconds_to_sec_nanosec([stamp])
    return factory.build_path(str(frame_id), (header_sec[0], header_nanosec[0]), secs,
                              nanosecs, positions, quaternions)


def contacts_from_message(msg):
    """``nav_msgs/Path`` (or ``geometry_msgs/PoseArray``) -> list of contact dicts.

    The inverse of :func:`contacts_to_path`: each dict has ``point`` (3,), ``normal`` (3,),
    unit), ``depth`` (m) and ``time`` (s from the rollout's first pose; None when the pose
    stamp is zero, or the message is a PoseArray).
    """
    header = header_to_seconds(msg.header)
    out = []
    for item in msg.poses:
        pose = getattr(item, "pose", item)          # PoseStamped (Path) or Pose (PoseArray)
        stamp = getattr(item, "header", None)
        time = None
        if stamp is not None and (stamp.stamp.sec or stamp.stamp.nanosec):
            time = header_to_seconds(stamp) - header
            if not math.isfinite(time) or time < -1e-6:
                raise ValueError(f"contact stamps must not be before the header stamp "
                                 f"{header:.9f} s, got {header + time:.9f} s.")
            time = max(0.0, time)
        p, q = pose.position, pose.orientation
        quat = np.array([q.x, q.y, q.z, q.w], dtype=float)
        if not np.all(np.isfinite(quat)) or np.linalg.norm(quat) == 0:
            raise ValueError(f"contact orientation must be a finite non-zero quaternion, got "
                             f"{quat.tolist()}.")
        R = _quat_to_matrix(quat)
        normal = R[:, 0]
        zero_roll = _quat_to_matrix(quaternion_from_x_axis(normal, 0.0))
        # roll = angle from the zero-roll y axis to the actual y axis, about the normal
        y0, y1 = zero_roll[:, 1], R[:, 1]
        roll = math.atan2(float(np.dot(np.cross(y0, y1), normal)), float(np.dot(y0, y1)))
        if roll < -1e-6:
            roll += 2.0 * math.pi
        roll = max(roll, 0.0)
        out.append({"point": np.array([p.x, p.y, p.z], dtype=float), "normal": normal,
                    "depth": roll * CONTACT_DEPTH_PER_RADIAN, "time": time})
    return out


# --------------------------------------------------------------------------- joints

def joint_state(factory, names, positions, velocities=None, *, stamp, frame_id=""):
    """``sensor_msgs/JointState`` (no efforts)."""
    positions = np.asarray(positions, dtype=float)
    if velocities is None:
        velocities = np.zeros_like(positions)
    velocities = np.asarray(velocities, dtype=float)
    return factory.make("sensor_msgs/msg/JointState",
                        header=make_header(factory, stamp, frame_id),
                        name=[str(n) for n in names], position=factory.float64_seq(positions),
                        velocity=factory.float64_seq(velocities),
                        effort=factory.float64_seq(np.zeros(0)))
