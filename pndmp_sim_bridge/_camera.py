"""The overhead RGB-D camera of the grasp scene: rendering and its exact camera model.

The camera looks straight down from ``SceneConfig.camera_position``; the image's "up" is world
+x (away from the robot). The pinhole model is derived from PyBullet's view and projection
matrices. TinyRenderer puts pixel centres on integer coordinates counted from the *bottom* row
and then flips the rows (see docs/ARCHITECTURE.md), so in the OpenCV convention of
:class:`~pndmp_perception.CameraModel` the centred frustum has ``cx = width / 2`` and
``cy = height / 2 - 1``, not the textbook ``(width - 1) / 2, (height - 1) / 2`` (half a pixel
off); test/sim/test_camera.py holds the model to the renderer.
"""
from __future__ import annotations

import math
import time

import numpy as np

from pndmp_perception import CameraModel

__all__ = ["OverheadCamera"]


class OverheadCamera:
    """Renders RGB-D frames of a :class:`GraspScene` and knows their camera model.

    Parameters
    ----------
    scene : GraspScene
    width, height : int, optional
        Image size; the scene config's ``image_size`` by default.
    """

    def __init__(self, scene, width=None, height=None):
        cfg = scene.config
        self.scene = scene
        self.width = int(width or cfg.image_size[0])
        self.height = int(height or cfg.image_size[1])
        self.near, self.far = cfg.camera_near, cfg.camera_far
        eye = np.asarray(cfg.camera_position, float)
        target = eye - np.array([0.0, 0.0, 1.0])
        up = np.array([1.0, 0.0, 0.0])
        c = scene.client
        self.view = c.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist())
        self.proj = c.computeProjectionMatrixFOV(cfg.camera_fov_deg, self.width / self.height,
                                                 self.near, self.far)
        # OpenGL view matrix (column-major): camera frame x right, y up, z backward.
        V = np.array(self.view).reshape(4, 4).T
        world_from_gl = np.linalg.solve(V, np.eye(4))
        gl_from_cv = np.diag([1.0, -1.0, -1.0, 1.0])
        world_from_cv = world_from_gl @ gl_from_cv
        f = self.height / (2.0 * math.tan(math.radians(cfg.camera_fov_deg) / 2.0))
        self.model = CameraModel(f, f, self.width / 2.0, self.height / 2.0 - 1.0,
                                 self.width, self.height, world_from_cv)
        self.last_render_time = float("nan")

    def render(self):
        """Render one frame.

        Returns
        -------
        rgb : ndarray of shape (height, width, 3), uint8
        depth : ndarray of shape (height, width), float32
            Metric depth (camera-frame z), m.
        camera : CameraModel
        """
        c = self.scene.client
        t0 = time.perf_counter()
        _, _, rgba, zbuf, _ = c.getCameraImage(
            self.width, self.height, self.view, self.proj, shadow=0,
            renderer=c.ER_TINY_RENDERER, flags=c.ER_NO_SEGMENTATION_MASK)
        rgb = np.ascontiguousarray(np.reshape(rgba, (self.height, self.width, 4))[:, :, :3],
                                   dtype=np.uint8)
        d = np.reshape(zbuf, (self.height, self.width)).astype(np.float64)
        depth = (self.far * self.near / (self.far - (self.far - self.near) * d)).astype(
            np.float32)
        self.last_render_time = time.perf_counter() - t0
        return rgb, depth, self.model
