"""Executors of the experiments: point robots among circular or spherical obstacles."""
from __future__ import annotations

import numbers

import numpy as np

from pndmp_core.dagger import Contact, Outcome, informative_negative
from pndmp_core.validation import check_array, check_scalar


# --------------------------------------------------------------------------- 2-D executor

class CircleObstacleExecutor:
    """Executor for point robots among circular (2-D) or spherical obstacles.

    Each segment of the planned path is checked against every obstacle (closest point on the
    segment, so a coarse path cannot tunnel through). A segment whose clearance
    ``|q - c| - radius - margin`` is negative is a contact: point ``q`` (the closest point of
    the path), normal from ``q`` to the centre, depth the clearance deficit.

    Parameters
    ----------
    centers : array-like of shape (n_obstacles, n_dims) or (n_dims,)
        Obstacle centres.
    radii : float or array-like of shape (n_obstacles,)
        Obstacle radii (> 0), position units.
    margin : float, default=0.0
        Required clearance (>= 0): the robot's radius plus a safety margin.
    stop_at_contact : bool, default=False
        Cut the executed path at the first contact (a robot that stops on collision).
    build_negative : bool, default=True
        Put :func:`informative_negative` of a failed rollout in ``Outcome.negative``.
    push, window : see :func:`informative_negative`.
    """

    def __init__(self, centers, radii, *, margin=0.0, stop_at_contact=False,
                 build_negative=True, push=0.5, window=30):
        centers = np.atleast_2d(np.asarray(centers, dtype=float))
        self.centers = check_array(centers, "centers", ndim=2)
        radii = np.broadcast_to(np.asarray(radii, dtype=float), (self.centers.shape[0],))
        if np.any(~np.isfinite(radii)) or np.any(radii <= 0):
            raise ValueError(f"radii must be finite and > 0, got {radii.tolist()}.")
        self.radii = radii.copy()
        self.margin = check_scalar(margin, "margin", low=0.0)
        self.stop_at_contact = bool(stop_at_contact)
        self.build_negative = bool(build_negative)
        self.push = check_scalar(push, "push", low=0.0, low_closed=False)
        self.window = check_scalar(window, "window", kind=numbers.Integral, low=1)

    def clearance(self, path):
        """Per-segment clearance and closest points.

        Parameters
        ----------
        path : array-like of shape (n, n_dims)

        Returns
        -------
        clearance : ndarray of shape (n - 1, n_obstacles)
            Signed clearance ``|q - c| - radius - margin`` of each segment.
        closest : ndarray of shape (n - 1, n_obstacles, n_dims)
            Closest point of each segment to each centre.
        """
        path = check_array(path, "path", ndim=2, min_rows=2)
        if path.shape[1] != self.centers.shape[1]:
            raise ValueError(
                f"path must have {self.centers.shape[1]} columns, got {path.shape[1]}."
            )
        a = path[:-1, None, :]
        ab = (path[1:] - path[:-1])[:, None, :]
        ac = self.centers[None, :, :] - a
        len2 = np.sum(ab * ab, axis=-1)
        u = np.clip(np.sum(ac * ab, axis=-1) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
        closest = a + u[..., None] * ab
        dist = np.linalg.norm(self.centers[None] - closest, axis=-1)
        return dist - self.radii[None, :] - self.margin, closest

    def execute(self, trajectory):
        """Check ``trajectory.position`` for collisions; see the class docstring."""
        planned = np.asarray(trajectory.position, dtype=float)
        times = np.asarray(trajectory.t, dtype=float)
        clear, closest = self.clearance(planned)
        seg_clear = clear.min(axis=1)
        seg_obst = clear.argmin(axis=1)
        bad = np.flatnonzero(seg_clear < 0)
        contacts = []
        for i in bad:  # one contact per colliding segment (few; not a hot path)
            k = seg_obst[i]
            q = closest[i, k]
            to_c = self.centers[k] - q
            nrm = np.linalg.norm(to_c)
            if nrm == 0:  # path through the exact centre: use the segment's normal
                d = planned[i + 1] - planned[i]
                to_c = np.zeros_like(d)
                to_c[:2] = [-d[1], d[0]] if d.size >= 2 else [1.0]
                nrm = np.linalg.norm(to_c)
            # index: the waypoint of the segment nearer to the contact point
            end = i + 1 if np.linalg.norm(q - planned[i + 1]) < np.linalg.norm(q - planned[i]) \
                else i
            contacts.append(Contact(index=int(end), point=q.copy(), normal=to_c / nrm,
                                    depth=float(-seg_clear[i])))
        success = not contacts
        executed = planned
        exec_times = times
        if contacts and self.stop_at_contact:
            cut = contacts[0].index + 1
            executed = planned[:cut]
            exec_times = times[:cut]
            contacts = [c for c in contacts if c.index < cut]
        negative = None
        if contacts and self.build_negative:
            negative = informative_negative(planned, contacts, push=self.push,
                                            window=self.window, executed=executed)
        return Outcome(success=success, executed_path=executed.copy(), times=exec_times.copy(),
                       contacts=contacts, min_clearance=float(seg_clear.min()),
                       negative=negative,
                       info={"n_colliding_segments": int(bad.size)})
