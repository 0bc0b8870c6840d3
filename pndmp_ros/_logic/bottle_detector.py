"""The bottle detector's behaviour: pair image, depth and camera info; publish the pose.

Frames are paired by stamp (image and depth within ``max_skew`` seconds); each pair is
detected once. The camera's pose in the world is a parameter (``camera_pose``: the 4 x 4
``world_from_camera`` of the optical frame, row-major), since CameraInfo carries only the
intrinsics. ``bottle_pose`` is the centre of the cap's top face in the world frame with the
yaw (cap to sticker) as a rotation about +z; the identity when the yaw is unknown.
"""
from __future__ import annotations

import logging

import numpy as np

from .. import conversions as cv

__all__ = ["BottleDetectorCore"]

_log = logging.getLogger(__name__)


def check_pose_matrix(values, name="camera_pose"):
    """Return the 4 x 4 rigid transform of 16 row-major values; ValueError otherwise."""
    m = np.asarray(values, dtype=float)
    if m.size != 16:
        raise ValueError(f"{name} must have 16 values (a row-major 4 x 4), got {m.size}.")
    m = m.reshape(4, 4)
    R = m[:3, :3]
    if (not np.all(np.isfinite(m)) or not np.allclose(m[3], [0, 0, 0, 1])
            or not np.allclose(R.T @ R, np.eye(3), atol=1e-6)
            or np.linalg.det(R) < 0):
        raise ValueError(f"{name} must be a rigid transform (rotation and translation, last "
                         f"row 0 0 0 1), got {m.tolist()}.")
    return m


class BottleDetectorCore:
    """Runs a :class:`pndmp_perception.BottleDetector` on paired camera frames.

    Parameters
    ----------
    detector : BottleDetector
    factory : MessageFactory
    publish : callable
        ``publish(endpoint_name, msg)``.
    world_from_camera : array-like of shape (4, 4) or (16,)
        Pose of the camera optical frame in the world.
    world_frame : str, default="world"
    max_skew : float, default=0.02
        Largest stamp difference (s) between a paired image and depth frame.
    log : logger-like, optional
    """

    def __init__(self, detector, factory, *, publish, world_from_camera, world_frame="world",
                 max_skew=0.02, log=None):
        self.detector = detector
        self.factory = factory
        self.publish = publish
        self.world_from_camera = check_pose_matrix(world_from_camera)
        self.world_frame = str(world_frame)
        self.max_skew = float(max_skew)
        self.log = log if log is not None else _log
        self._rgb = None           # (stamp, msg)
        self._depth = None
        self._info = None
        self._done_stamp = None
        self.last_detection = None
        self._misses = 0

    def detect(self, rgb, depth, info_msg):
        """Detect in arrays with the camera model of ``info_msg``; returns a Detection."""
        camera = cv.camera_model_from_info(info_msg, self.world_from_camera)
        return self.detector.detect(rgb, depth, camera)

    def on_image(self, msg):
        """sensor_msgs/Image (rgb8) on ``camera/image_raw``."""
        self._rgb = (cv.header_to_seconds(msg.header), msg)
        return self._try()

    def on_depth(self, msg):
        """sensor_msgs/Image (32FC1) on ``camera/depth``."""
        self._depth = (cv.header_to_seconds(msg.header), msg)
        return self._try()

    def on_camera_info(self, msg):
        """sensor_msgs/CameraInfo on ``camera/camera_info``."""
        self._info = msg
        return self._try()

    def _try(self):
        if self._rgb is None or self._depth is None or self._info is None:
            return None
        (t_rgb, rgb_msg), (t_depth, depth_msg) = self._rgb, self._depth
        if abs(t_rgb - t_depth) > self.max_skew or self._done_stamp == t_rgb:
            return None
        self._done_stamp = t_rgb
        try:
            rgb = cv.image_to_array(rgb_msg)
            depth = cv.image_to_array(depth_msg)
            if rgb_msg.encoding == "bgr8":
                rgb = rgb[:, :, ::-1]
            if rgb.ndim != 3 or rgb.shape[2] != 3 or depth.ndim != 2 \
                    or depth.shape != rgb.shape[:2]:
                raise ValueError(f"image and depth must be (H, W, 3) and (H, W), got "
                                 f"{rgb.shape} and {depth.shape}.")
            detection = self.detect(rgb, depth.astype(np.float32), self._info)
        except (ValueError, TypeError) as exc:
            self.log.warning(f"camera frame refused: {exc}")
            return None
        self.last_detection = detection
        if not detection.found:
            self._misses += 1
            if self._misses in (1, 10) or self._misses % 100 == 0:
                self.log.warning(f"no bottle in the frame at {t_rgb:.3f} s ({self._misses} "
                                 f"frames): {detection.reason}")
            return detection
        self._misses = 0
        yaw = detection.yaw if detection.yaw is not None else 0.0
        q = cv.yaw_to_quaternion(yaw) if detection.yaw_known else np.array([0.0, 0, 0, 1])
        self.publish("bottle_pose", cv.pose_stamped(self.factory, detection.position, q,
                                                    frame_id=self.world_frame, stamp=t_rgb))
        return detection
