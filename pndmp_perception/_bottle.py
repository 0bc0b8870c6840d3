"""Bottle detector: red cap and red sticker in an RGB-D frame (paper figure 16).

Steps (OpenCV + numpy only; works on any RGB-D camera with a known :class:`CameraModel`):

1. Red-channel segmentation: a pixel is red when ``R - max(G, B) >= red_margin`` and
   ``R >= min_red`` (robust to shading, unlike a fixed threshold on R alone).
2. External contours of the red mask. The cap is the largest contour that is compact
   (circularity ``4 pi A / P^2 >= min_circularity``) with at least ``min_cap_area`` pixels.
3. Position: the cap's pixels (filled contour, eroded by one pixel against mixed edge pixels) are
   back-projected with their depth; the points within ``top_tolerance`` of the highest ones are
   the cap's top face, whose mean is the position (the top face's centre, on the bottle's axis).
   The bottle is assumed upright, world z up.
4. Attitude: the sticker is the largest other red contour whose back-projected centroid lies
   ``sticker_distance`` (min, max) from the cap's axis; the yaw is the world-frame angle
   ``atan2(dy, dx)`` from the cap's centre to the sticker's centroid. With no such contour, or
   one smaller than ``min_sticker_area`` pixels (mostly hidden: its centroid would be biased),
   the yaw is reported unknown rather than guessed.

The confidence is the cap contour's circularity times the fraction of its pixels that had a
valid depth and fell on the top face, in [0, 1].
"""
from __future__ import annotations

import dataclasses
import math
import time

import cv2
import numpy as np

__all__ = ["Detection", "BottleDetector"]


@dataclasses.dataclass
class Detection:
    """Result of :meth:`BottleDetector.detect`.

    Attributes
    ----------
    found : bool
    position : ndarray of shape (3,) or None
        Centre of the cap's top face in the world frame, m.
    yaw : float or None
        World-frame yaw (rad, in (-pi, pi]) from the cap to the sticker; None when unknown.
    confidence : float
        In [0, 1]; 0 when not found.
    yaw_known : bool
    cap_pixel : ndarray of shape (2,) or None
        Pixel (u, v) centroid of the cap's top face.
    sticker_pixel : ndarray of shape (2,) or None
    cap_contour, sticker_contour : ndarray of shape (n_points, 1, 2) or None
        OpenCV contours (for drawing).
    n_cap_pixels, n_sticker_pixels : int
    reason : str
        Why not found or why the yaw is unknown ("" otherwise).
    time : float
        Detector wall time, s.
    """

    found: bool
    position: np.ndarray | None = None
    yaw: float | None = None
    confidence: float = 0.0
    yaw_known: bool = False
    cap_pixel: np.ndarray | None = None
    sticker_pixel: np.ndarray | None = None
    cap_contour: np.ndarray | None = None
    sticker_contour: np.ndarray | None = None
    n_cap_pixels: int = 0
    n_sticker_pixels: int = 0
    reason: str = ""
    time: float = 0.0

    def to_dict(self):
        """JSON-able summary (no contours)."""
        f = (lambda a: None if a is None else [float(x) for x in a])
        return {"found": self.found, "position": f(self.position), "yaw": self.yaw,
                "yaw_known": self.yaw_known, "confidence": self.confidence,
                "cap_pixel": f(self.cap_pixel), "sticker_pixel": f(self.sticker_pixel),
                "n_cap_pixels": self.n_cap_pixels, "n_sticker_pixels": self.n_sticker_pixels,
                "reason": self.reason, "time": self.time}


class BottleDetector:
    """Find a bottle by its red cap and red sticker in an RGB-D frame.

    Parameters
    ----------
    red_margin : int, default=60
        Minimum ``R - max(G, B)`` (0-255) of a red pixel.
    min_red : int, default=70
        Minimum R of a red pixel.
    min_cap_area : int, default=40
        Minimum cap contour area, px.
    min_circularity : float, default=0.6
        Minimum ``4 pi A / P^2`` of the cap contour.
    min_sticker_area : int, default=25
        Below this sticker area (px) the yaw is reported unknown.
    sticker_distance : (float, float), default=(0.008, 0.06)
        Accepted distance (m) of the sticker's centroid from the cap's axis.
    top_tolerance : float, default=0.004
        Points within this height (m) of the cap's highest points form its top face.
    """

    def __init__(self, *, red_margin=60, min_red=70, min_cap_area=40, min_circularity=0.6,
                 min_sticker_area=25, sticker_distance=(0.008, 0.06), top_tolerance=0.004):
        self.red_margin = int(red_margin)
        self.min_red = int(min_red)
        self.min_cap_area = float(min_cap_area)
        self.min_circularity = float(min_circularity)
        self.min_sticker_area = float(min_sticker_area)
        lo, hi = sticker_distance
        if not 0 <= lo < hi:
            raise ValueError(f"sticker_distance must be (min, max) with 0 <= min < max, got "
                             f"{sticker_distance}.")
        self.sticker_distance = (float(lo), float(hi))
        self.top_tolerance = float(top_tolerance)

    # ------------------------------------------------------------------ steps
    def red_mask(self, rgb):
        """Binary mask (H, W) uint8 (0 or 255) of the red pixels of an RGB uint8 image."""
        r, g, b = cv2.split(rgb)
        dominance = cv2.subtract(r, cv2.max(g, b))     # saturating uint8
        _, m1 = cv2.threshold(dominance, self.red_margin - 1, 255, cv2.THRESH_BINARY)
        _, m2 = cv2.threshold(r, self.min_red - 1, 255, cv2.THRESH_BINARY)
        return cv2.bitwise_and(m1, m2)

    @staticmethod
    def _blob_pixels(contour, erode):
        """Pixel coordinates (u, v) inside ``contour`` (filled), optionally eroded by 1 px."""
        x, y, w, h = cv2.boundingRect(contour)
        roi = np.zeros((h + 2, w + 2), np.uint8)
        cv2.drawContours(roi, [contour - np.array([x - 1, y - 1])], -1, 255, thickness=-1)
        if erode:
            eroded = cv2.erode(roi, np.ones((3, 3), np.uint8))
            if cv2.countNonZero(eroded) >= 4:
                roi = eroded
        vv, uu = np.nonzero(roi)
        return uu + (x - 1), vv + (y - 1)

    def _points(self, u, v, depth, camera, mask=None):
        d = depth[v, u].astype(float)
        ok = np.isfinite(d) & (d > 0)
        if mask is not None:
            ok &= mask[v, u] > 0
        return camera.back_project(u[ok], v[ok], d[ok]), u[ok], v[ok], int(ok.size)

    # ------------------------------------------------------------------ API
    def detect(self, rgb, depth, camera):
        """Detect the bottle.

        Parameters
        ----------
        rgb : ndarray of shape (height, width, 3), uint8
            RGB image (not BGR).
        depth : ndarray of shape (height, width)
            Metric depth (camera-frame z), m; NaN or <= 0 where unknown.
        camera : CameraModel

        Returns
        -------
        Detection
        """
        t0 = time.perf_counter()
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be an (H, W, 3) uint8 image, got shape {rgb.shape} "
                             f"dtype {rgb.dtype}.")
        depth = np.asarray(depth)
        if depth.shape != rgb.shape[:2]:
            raise ValueError(f"depth must have shape {rgb.shape[:2]}, got {depth.shape}.")
        mask = self.red_mask(rgb)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        blobs = []
        for cnt in contours:    # a handful of contours, not a per-pixel loop
            area = cv2.contourArea(cnt)
            if area < 4:
                continue
            perim = cv2.arcLength(cnt, True)
            circ = 4 * math.pi * area / (perim * perim) if perim > 0 else 0.0
            blobs.append((area, circ, cnt))
        blobs.sort(key=lambda b: -b[0])
        cap = next((b for b in blobs
                    if b[0] >= self.min_cap_area and b[1] >= self.min_circularity), None)
        if cap is None:
            return Detection(found=False, reason="no red cap", time=time.perf_counter() - t0)
        area, circ, cnt = cap
        u, v = self._blob_pixels(cnt, erode=True)
        P, u, v, n_all = self._points(u, v, depth, camera, mask)
        if P.shape[0] < 4:
            return Detection(found=False, reason="no depth on the cap",
                             time=time.perf_counter() - t0)
        z_top = np.percentile(P[:, 2], 90)
        top = P[:, 2] >= z_top - self.top_tolerance
        position = P[top].mean(axis=0)
        cap_pixel = np.array([u[top].mean(), v[top].mean()])
        confidence = float(min(1.0, circ) * top.sum() / max(n_all, 1))
        det = Detection(found=True, position=position, confidence=confidence,
                        cap_pixel=cap_pixel, cap_contour=cnt, n_cap_pixels=int(top.sum()))
        # Sticker: the largest other red blob at the expected distance from the cap's axis.
        lo, hi = self.sticker_distance
        best = None
        for s_area, _, s_cnt in blobs:
            if s_cnt is cnt:
                continue
            su, sv = self._blob_pixels(s_cnt, erode=False)
            SP, su, sv, _ = self._points(su, sv, depth, camera, mask)
            if SP.shape[0] == 0:
                continue
            c = SP.mean(axis=0)
            dist = float(np.hypot(c[0] - position[0], c[1] - position[1]))
            if lo <= dist <= hi:
                best = (SP.shape[0], c, np.array([su.mean(), sv.mean()]), s_cnt)
                break       # blobs are sorted by area: the first match is the largest
        if best is None:
            det.reason = "sticker not seen"
        elif best[0] < self.min_sticker_area:
            det.reason = f"sticker too small ({best[0]} px)"
            det.sticker_contour = best[3]
            det.n_sticker_pixels = int(best[0])
        else:
            n_s, c, s_pix, s_cnt = best
            det.yaw = float(math.atan2(c[1] - position[1], c[0] - position[0]))
            det.yaw_known = True
            det.sticker_pixel = s_pix
            det.sticker_contour = s_cnt
            det.n_sticker_pixels = int(n_s)
        if not det.yaw_known:
            det.confidence *= 0.5
        det.time = time.perf_counter() - t0
        return det
