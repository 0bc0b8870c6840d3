"""Draw a :class:`Detection` on a camera frame (OpenCV)."""
from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["draw_detection"]


def draw_detection(rgb, detection, camera=None, *, truth=None):
    """Return a copy of ``rgb`` with the detection drawn on it.

    Parameters
    ----------
    rgb : ndarray of shape (height, width, 3), uint8
        RGB frame.
    detection : Detection
    camera : CameraModel, optional
        Used to draw the yaw arrow in the world frame and ``truth``.
    truth : array-like of shape (3,), optional
        True cap position (world, m), drawn as a small blue cross.

    Returns
    -------
    ndarray of shape (height, width, 3), uint8
        RGB image.
    """
    img = np.ascontiguousarray(np.asarray(rgb, np.uint8)[:, :, ::-1]).copy()   # BGR for cv2
    green, yellow, blue = (0, 220, 0), (0, 220, 255), (255, 80, 0)
    if detection.found:
        cv2.drawContours(img, [detection.cap_contour], -1, green, 1)
        if detection.sticker_contour is not None:
            cv2.drawContours(img, [detection.sticker_contour], -1, yellow, 1)
        u, v = np.round(detection.cap_pixel).astype(int)
        cv2.drawMarker(img, (int(u), int(v)), green, cv2.MARKER_CROSS, 12, 1)
        if detection.yaw_known and camera is not None:
            p0 = np.asarray(detection.position, float)
            p1 = p0 + 0.05 * np.array([math.cos(detection.yaw), math.sin(detection.yaw), 0.0])
            uv, _ = camera.project(np.stack([p0, p1]))
            a, b = np.round(uv).astype(int)
            cv2.arrowedLine(img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), yellow, 2,
                            tipLength=0.25)
        x, y, z = detection.position
        yaw = "yaw unknown" if not detection.yaw_known else \
            f"yaw {math.degrees(detection.yaw):.1f} deg"
        text = f"bottle ({x:.3f}, {y:.3f}, {z:.3f}) m  {yaw}  conf {detection.confidence:.2f}"
    else:
        text = f"not found: {detection.reason}"
    if truth is not None and camera is not None:
        uv, _ = camera.project(np.asarray(truth, float)[None])
        cv2.drawMarker(img, tuple(int(t) for t in np.round(uv[0])), blue, cv2.MARKER_TILTED_CROSS,
                       8, 1)
    cv2.rectangle(img, (0, 0), (img.shape[1], 20), (0, 0, 0), -1)
    cv2.putText(img, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (255, 255, 255), 1,
                cv2.LINE_AA)
    return img[:, :, ::-1].copy()
