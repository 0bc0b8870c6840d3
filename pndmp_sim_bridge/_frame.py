"""The transfer frame: a horizontal frame from a task's start towards its goal.

Demonstrations between different pairs of cells differ by a rotation about z and a
translation; expressed in the frame whose origin is the start's (x, y) and whose x axis points
horizontally at the goal, they all run along +x from (0, 0, z0) to (L, 0, zg). The DMP is
learned and planned in this frame (heights stay absolute), and paths, contact points and
normals are mapped between the frames by these rigid maps.
"""
from __future__ import annotations

import numpy as np

__all__ = ["TaskFrame"]


class TaskFrame:
    """Rigid frame: origin ``(start_x, start_y, 0)``, x axis horizontal towards the goal.

    Parameters
    ----------
    start, goal : array-like of shape (3,)
        World positions, m. When their (x, y) coincide the frame is the world's, shifted.
    """

    def __init__(self, start, goal):
        start = np.asarray(start, float)
        goal = np.asarray(goal, float)
        d = goal[:2] - start[:2]
        n = np.linalg.norm(d)
        c, s = (d / n) if n > 0 else (1.0, 0.0)
        self.R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])   # world_from_task
        self.origin = np.array([start[0], start[1], 0.0])

    def to_world(self, points):
        """Task-frame points (..., 3) -> world points (..., 3)."""
        return np.asarray(points, float) @ self.R.T + self.origin

    def to_task(self, points):
        """World points (..., 3) -> task-frame points (..., 3)."""
        return (np.asarray(points, float) - self.origin) @ self.R

    def vector_to_task(self, vectors):
        """World vectors (..., 3) -> task-frame vectors (..., 3)."""
        return np.asarray(vectors, float) @ self.R

    def vector_to_world(self, vectors):
        """Task-frame vectors (..., 3) -> world vectors (..., 3)."""
        return np.asarray(vectors, float) @ self.R.T
