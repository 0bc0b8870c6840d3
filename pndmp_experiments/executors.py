"""Executors of the experiments: point robots among circles / spheres or axis-aligned boxes."""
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


# --------------------------------------------------------------------------- box executor

class BoxObstacleExecutor:
    """Executor for a point robot among axis-aligned boxes (2-D rectangles, 3-D boxes).

    Contacts as a kinematic simulator reports them (one per waypoint, like
    ``pndmp_sim_bridge``'s playback): every waypoint ``p`` whose clearance
    ``sdf(p) - margin`` is negative is a contact at ``p`` with depth ``margin - sdf(p)`` and
    the normal from the robot into the box, ``-grad sdf(p)``. Outside a box that is the
    direction to its nearest surface point (it turns smoothly round an edge); inside, the
    penetration solver's exit direction reversed: the normal of the NEAREST face, which jumps
    where two faces are equally near (a path deep inside a narrow box gets side-face normals,
    along the motion, and depths capped by the half width).

    Parameters
    ----------
    lows, highs : array-like of shape (n_boxes, n_dims) or (n_dims,)
        Lower and upper corners of each box (``highs > lows``).
    margin : float, default=0.0
        Required clearance (>= 0).
    build_negative : bool, default=True
        Put :func:`informative_negative` of a failed rollout in ``Outcome.negative``.
    push, window : see :func:`informative_negative`.
    """

    def __init__(self, lows, highs, *, margin=0.0, build_negative=True, push=0.5, window=30):
        lows = check_array(np.atleast_2d(np.asarray(lows, dtype=float)), "lows", ndim=2)
        highs = check_array(np.atleast_2d(np.asarray(highs, dtype=float)), "highs", ndim=2)
        if lows.shape != highs.shape:
            raise ValueError(f"highs must have the shape of lows {lows.shape}, got "
                             f"{highs.shape}.")
        if np.any(highs <= lows):
            raise ValueError(f"highs must exceed lows in every dimension, got lows "
                             f"{lows.tolist()} and highs {highs.tolist()}.")
        self.lows, self.highs = lows, highs
        self.margin = check_scalar(margin, "margin", low=0.0)
        self.build_negative = bool(build_negative)
        self.push = check_scalar(push, "push", low=0.0, low_closed=False)
        self.window = check_scalar(window, "window", kind=numbers.Integral, low=1)

    def signed_distance(self, points):
        """Signed distance (n, n_boxes) of ``points`` (n, n_dims) to each box and its gradient.

        Returns
        -------
        sdf : ndarray of shape (n, n_boxes)
            Distance to the box, negative inside (minus the distance to the nearest face).
        grad : ndarray of shape (n, n_boxes, n_dims)
            Unit gradient of ``sdf`` (outward); inside, the nearest face's outward normal.
        """
        points = check_array(points, "points", ndim=2)
        if points.shape[1] != self.lows.shape[1]:
            raise ValueError(f"points must have {self.lows.shape[1]} columns, got "
                             f"{points.shape[1]}.")
        center = 0.5 * (self.lows + self.highs)
        half = 0.5 * (self.highs - self.lows)
        rel = points[:, None, :] - center[None]
        q = np.abs(rel) - half[None]
        sign = np.where(rel >= 0, 1.0, -1.0)
        outside = np.maximum(q, 0.0)
        dist_out = np.linalg.norm(outside, axis=-1)
        inner = np.max(q, axis=-1)
        sdf = np.where(dist_out > 0, dist_out, inner)
        grad_out = sign * outside / np.where(dist_out > 0, dist_out, 1.0)[..., None]
        face = np.argmax(q, axis=-1)
        grad_in = np.zeros_like(rel)
        face_sign = np.take_along_axis(sign, face[..., None], axis=-1)
        np.put_along_axis(grad_in, face[..., None], face_sign, axis=-1)
        grad = np.where((dist_out > 0)[..., None], grad_out, grad_in)
        return sdf, grad

    def clearance(self, path):
        """Clearance ``sdf - margin`` (n, n_boxes) of every waypoint of ``path`` (n, n_dims)."""
        return self.signed_distance(check_array(path, "path", ndim=2, min_rows=2))[0] \
            - self.margin

    def execute(self, trajectory):
        """Check ``trajectory.position`` waypoint by waypoint; see the class docstring."""
        planned = np.asarray(trajectory.position, dtype=float)
        times = np.asarray(trajectory.t, dtype=float)
        sdf, grad = self.signed_distance(planned)
        clear = sdf - self.margin
        k = np.argmin(clear, axis=1)
        rows = np.arange(len(planned))
        worst = clear[rows, k]
        contacts = [Contact(index=int(i), point=planned[i].copy(), normal=-grad[i, k[i]].copy(),
                            depth=float(-worst[i]))
                    for i in np.flatnonzero(worst < 0)]
        negative = None
        if contacts and self.build_negative:
            negative = informative_negative(planned, contacts, push=self.push,
                                            window=self.window)
        return Outcome(success=not contacts, executed_path=planned.copy(), times=times.copy(),
                       contacts=contacts, min_clearance=float(worst.min()), negative=negative,
                       info={"n_colliding_waypoints": len(contacts)})
