"""Pinhole camera model: intrinsics, pose, projection and back-projection.

Conventions (OpenCV): pixel ``(u, v)`` with ``u`` to the right and ``v`` down, integer
coordinates at pixel centres (pixel ``(0, 0)`` covers ``[-0.5, 0.5]^2``); camera frame with x
right, y down, z along the optical axis; ``depth`` is the z coordinate in the camera frame (what
a depth camera's metric depth image holds), in metres.
"""
from __future__ import annotations

import numpy as np

__all__ = ["CameraModel"]


class CameraModel:
    """An ideal pinhole camera with a known pose.

    Parameters
    ----------
    fx, fy : float
        Focal lengths in pixels.
    cx, cy : float
        Principal point in pixels (OpenCV convention, integer coordinates at pixel centres).
    width, height : int
        Image size in pixels.
    world_from_camera : array-like of shape (4, 4)
        Rigid transform mapping camera-frame points to world points.
    """

    def __init__(self, fx, fy, cx, cy, width, height, world_from_camera):
        self.fx, self.fy, self.cx, self.cy = float(fx), float(fy), float(cx), float(cy)
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"fx and fy must be > 0, got ({fx}, {fy}).")
        self.width, self.height = int(width), int(height)
        T = np.array(world_from_camera, dtype=float)
        if T.shape != (4, 4):
            raise ValueError(f"world_from_camera must have shape (4, 4), got {T.shape}.")
        R = T[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
            raise ValueError("world_from_camera must have a rotation block, got a non-orthonormal"
                             " one.")
        self.world_from_camera = T

    @property
    def K(self):
        """Intrinsic matrix (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def position(self):
        """Camera centre in the world frame (3,), m."""
        return self.world_from_camera[:3, 3].copy()

    def to_camera(self, points):
        """World points (n, 3) -> camera-frame points (n, 3)."""
        R = self.world_from_camera[:3, :3]
        t = self.world_from_camera[:3, 3]
        return (np.asarray(points, float) - t) @ R

    def project(self, points):
        """Project world points.

        Parameters
        ----------
        points : array-like of shape (n, 3)
            World points, m.

        Returns
        -------
        uv : ndarray of shape (n, 2)
            Pixel coordinates.
        depth : ndarray of shape (n,)
            Camera-frame z, m.
        """
        pc = self.to_camera(np.atleast_2d(points))
        z = pc[:, 2]
        uv = np.column_stack([self.fx * pc[:, 0] / z + self.cx, self.fy * pc[:, 1] / z + self.cy])
        return uv, z

    def back_project(self, u, v, depth):
        """World points of pixels ``(u, v)`` at camera-frame depth ``depth``.

        Parameters
        ----------
        u, v : array-like of shape (n,)
            Pixel coordinates.
        depth : array-like of shape (n,)
            Camera-frame z, m.

        Returns
        -------
        ndarray of shape (n, 3)
            World points, m.
        """
        z = np.asarray(depth, float)
        x = (np.asarray(u, float) - self.cx) / self.fx * z
        y = (np.asarray(v, float) - self.cy) / self.fy * z
        pc = np.stack([x, y, z], axis=-1)
        R = self.world_from_camera[:3, :3]
        return pc @ R.T + self.world_from_camera[:3, 3]

    def to_dict(self):
        """JSON-able description."""
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy,
                "width": self.width, "height": self.height,
                "world_from_camera": self.world_from_camera.tolist()}

    @classmethod
    def from_dict(cls, d):
        return cls(d["fx"], d["fy"], d["cx"], d["cy"], d["width"], d["height"],
                   d["world_from_camera"])

    def __repr__(self):
        return (f"CameraModel(fx={self.fx:.2f}, fy={self.fy:.2f}, cx={self.cx:.2f}, "
                f"cy={self.cy:.2f}, width={self.width}, height={self.height})")
