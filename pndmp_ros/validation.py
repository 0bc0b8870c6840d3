"""Screening of paths that arrive from outside (topics, service requests).

A bad path is refused with a :class:`BadInput` whose message says what was expected and what
came, in the form ``"<name> must be <rule>, got <value>."``; the nodes log it as a warning
and, for a service, return it as the failure message. Nothing here raises anything else.
"""
from __future__ import annotations

import numpy as np

__all__ = ["BadInput", "check_path", "check_frame", "check_point", "check_motion", "extent"]


class BadInput(ValueError):
    """Input from outside that the node refuses (logged as a warning, never fatal)."""


def check_frame(frame_id, expected, name="path"):
    """Refuse a non-empty ``frame_id`` other than ``expected`` (empty means ``expected``)."""
    if frame_id not in ("", expected):
        raise BadInput(f"{name} frame_id must be {expected!r} (or empty), got {frame_id!r}.")


def check_point(point, name):
    """Refuse a non-finite point."""
    point = np.asarray(point, dtype=float)
    if not np.all(np.isfinite(point)):
        raise BadInput(f"{name} must be finite, got {point.tolist()}.")
    return point


def check_path(path, *, expected_frame, max_poses, min_poses=2, name="path"):
    """Screen a :class:`pndmp_ros.conversions.PathArrays`.

    Parameters
    ----------
    path : PathArrays
    expected_frame : str
        The frame every pose must be in (an empty frame_id is taken as this one).
    max_poses, min_poses : int
        Bounds on the number of poses.
    name : str
        Used in the messages.

    Returns
    -------
    times : ndarray of shape (n_poses,) or None
        Seconds from the first pose; None when every pose has the same stamp (e.g. a path
        published by hand without stamps).
    positions : ndarray of shape (n_poses, 3)

    Raises
    ------
    BadInput
        Too few or too many poses, NaN or inf, a wrong frame, or stamps that do not increase
        strictly.
    """
    n = len(path.positions)
    if n < min_poses:
        raise BadInput(f"{name} must have at least {min_poses} poses, got {n}.")
    if n > max_poses:
        raise BadInput(f"{name} must have at most {max_poses} poses, got {n}.")
    check_frame(path.frame_id, expected_frame, name)
    wrong = sorted({f for f in path.pose_frames if f not in ("", expected_frame)})
    if wrong:
        raise BadInput(f"{name} pose frame_ids must be {expected_frame!r} (or empty), got "
                       f"{', '.join(map(repr, wrong))}.")
    bad = int(np.size(path.positions) - np.count_nonzero(np.isfinite(path.positions)))
    if bad:
        raise BadInput(f"{name} positions must be finite, got {bad} NaN or inf values.")
    stamps = np.asarray(path.stamps, dtype=float)
    if not np.all(np.isfinite(stamps)):
        raise BadInput(f"{name} stamps must be finite, got NaN or inf.")
    steps = np.diff(stamps)
    if np.all(steps == 0):
        return None, path.positions.copy()
    if np.any(steps == 0):
        first = int(np.flatnonzero(steps == 0)[0]) + 1
        raise BadInput(f"{name} stamps must increase strictly, got a duplicate stamp "
                       f"{stamps[first]:.9f} s at poses {first - 1} and {first}.")
    if np.any(steps <= 0):
        first = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise BadInput(f"{name} stamps must increase strictly, got {stamps[first]:.9f} s at "
                       f"pose {first} after {stamps[first - 1]:.9f} s.")
    return stamps - stamps[0], path.positions.copy()


def extent(positions):
    """Return the largest per-axis range of ``positions`` (n_poses, n_dims), in their units."""
    positions = np.asarray(positions, dtype=float)
    return float(np.max(np.ptp(positions, axis=0))) if len(positions) else 0.0


def check_motion(positions, *, min_extent, task_distance=None, min_relative_extent=0.0,
                 name="demonstration"):
    """Refuse a demonstration that does not move, or barely moves for the task.

    Parameters
    ----------
    positions : array-like of shape (n_poses, 3)
        Metres.
    min_extent : float
        Smallest :func:`extent` accepted, metres.
    task_distance : float or None
        The task's start-goal distance in metres (the collector gives the median of the
        stored positives'); None skips the relative test.
    min_relative_extent : float, default=0.0
        Smallest extent accepted as a fraction of ``task_distance``.
    name : str

    Raises
    ------
    BadInput
        ``"the demonstration does not move: extent 0.0 mm, at least 1 mm is needed"`` and the
        relative form.
    """
    size = extent(positions)
    if size < min_extent:
        raise BadInput(f"the {name} does not move: extent {size * 1e3:.1f} mm, at least "
                       f"{min_extent * 1e3:g} mm is needed")
    if task_distance is not None and min_relative_extent > 0:
        needed = min_relative_extent * float(task_distance)
        if size < needed:
            raise BadInput(f"the {name} barely moves: extent {size * 1e3:.1f} mm, at least "
                           f"{min_relative_extent:.0%} of the stored positives' start-goal "
                           f"distance ({task_distance * 1e3:.1f} mm) is needed")
