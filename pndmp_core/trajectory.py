"""The trajectory object that :meth:`pndmp_core.PNDMP.generate` returns."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """A generated motion, in real time units.

    Attributes
    ----------
    t : ndarray of shape (n_steps,)
        Times in seconds, from 0 to the duration.
    position : ndarray of shape (n_steps, n_dims)
        Positions, in the units of the demonstrations.
    velocity : ndarray of shape (n_steps, n_dims)
        Velocities, units per second.
    acceleration : ndarray of shape (n_steps, n_dims)
        Accelerations, units per second squared.
    force_covariance : ndarray of shape (n_steps, n_dims, n_dims)
        GMR conditional covariance of the forcing term f itself at every step (the applied
        term s*f has s^2 times it; with amplitude scaling both sides are multiplied by
        diag(g - y0) of the scaled dimensions).
    start, goal : ndarray of shape (n_dims,)
        The requested start and goal.
    negative_weight : float
        The negative weight (lambda) the trajectory was generated at.
    end_index : int
        Index of the sample at the requested duration (x = 1); later samples, if any, are the
        settling tail (see ``PNDMP(settle=...)``).
    orientation : ndarray of shape (n_steps, 4) or None
        The tip's orientation at every time, unit quaternions in ROS order (x, y, z, w),
        sign-continuous; None when the model learned no orientation (docs/method.md, 1.8).
    angular_velocity : ndarray of shape (n_steps, 3) or None
        World-frame angular velocity, rad/s; None with ``orientation``.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    force_covariance: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    negative_weight: float
    end_index: int = -1
    orientation: np.ndarray | None = None
    angular_velocity: np.ndarray | None = None

    @property
    def duration(self):
        """Duration in seconds."""
        return float(self.t[-1] - self.t[0])

    @property
    def goal_error(self):
        """Euclidean distance between the last position and the goal."""
        return float(np.linalg.norm(self.position[-1] - self.goal))

    def __len__(self):
        return len(self.t)
