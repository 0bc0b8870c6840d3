"""Screening of paths that arrive from outside (topics, service requests).

A bad path is refused with a :class:`BadInput` whose message says what was expected and what
came, in the form ``"<name> must be <rule>, got <value>."``; the nodes log it as a warning
and, for a service, return it as the failure message. Nothing here raises anything else.
"""
from __future__ import annotations

import numpy as np

__all__ = ["BadInput", "check_path", "check_frame", "check_point"]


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
    if np.any(steps <= 0):
        first = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise BadInput(f"{name} stamps must increase strictly, got {stamps[first]:.9f} s at "
                       f"pose {first} after {stamps[first - 1]:.9f} s.")
    return stamps - stamps[0], path.positions.copy()
