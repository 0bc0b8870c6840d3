"""Orientations carried by demonstrations: where they are, checked and resampled (method 1.8).

A positive demonstration (any form of :mod:`pndmp_core.demonstration`) may carry the tip's
orientation, unit quaternions in ROS order (x, y, z, w), one per position:

- a tuple ``(times (n_samples,), positions (n_samples, n_dims), orientations (n_samples, 4))``;
- a mapping with ``"orientations"`` beside ``"positions"``;
- a :class:`~pndmp_core.trajectory.Trajectory` whose ``orientation`` is set (up to its
  ``end_index``, like its positions);
- or the orientations go separately, ``PNDMP.fit(..., orientations=[...])``, one array per
  positive.

They are resampled to the positions' uniform grid with the same spline
(:func:`~pndmp_core.dmp.resample_quaternions`).
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..demonstration import as_demonstration
from ._quaternion import check_quaternions, resample_quaternions

__all__ = ["orientation_paths", "split_orientation", "split_orientations"]


def split_orientation(demo, name):
    """A demonstration without its orientations, and the orientations (or None).

    Parameters
    ----------
    demo : array, tuple, mapping or Trajectory
        Any demonstration form (see the module docstring).
    name : str
        Used in error messages, e.g. ``"positives[3]"``.

    Returns
    -------
    demo : array, tuple, mapping or Trajectory
        What :func:`~pndmp_core.demonstration.as_demonstration` takes (a 3-tuple loses its
        third array; other forms are returned as they are).
    orientations : array-like of shape (n_samples, 4) or None
        Unchecked.

    Raises
    ------
    ValueError
        A mapping with the key ``"orientation"`` (the key is ``"orientations"``).
    """
    if isinstance(demo, tuple) and len(demo) == 3:
        return (demo[0], demo[1]), demo[2]
    if isinstance(demo, Mapping):
        if "orientation" in demo:
            raise ValueError(f"{name} must hold its quaternions under the key 'orientations', "
                             "got the key 'orientation'.")
        return demo, demo.get("orientations")
    q = getattr(demo, "orientation", None) if hasattr(demo, "position") else None
    if q is not None:
        end = int(getattr(demo, "end_index", -1))
        q = np.asarray(q)[:None if end < 0 else end + 1]
    return demo, q


def split_orientations(demos, orientations, name):
    """:func:`split_orientation` of every demonstration, or the ``orientations`` given apart.

    Parameters
    ----------
    demos : list of demonstrations
    orientations : sequence of array-like of shape (n_samples, 4) or None
        One per demonstration, when they are not inside the demonstrations.
    name : str
        ``"positives"`` or ``"negatives"``, for error messages.

    Returns
    -------
    demos : list
        The demonstrations without orientations.
    quats : list of (array-like of shape (n_samples, 4) or None)

    Raises
    ------
    ValueError
        ``orientations`` of another length than ``demos``, or given while a demonstration
        carries its own.
    """
    pairs = [split_orientation(d, f"{name}[{i}]") for i, d in enumerate(demos)]
    demos, quats = [p[0] for p in pairs], [p[1] for p in pairs]
    if orientations is None:
        return demos, quats
    orientations = list(orientations)
    if len(orientations) != len(demos):
        raise ValueError(f"orientations must have one entry per positive demonstration, got "
                         f"{len(orientations)} for {len(demos)}.")
    inside = [i for i, q in enumerate(quats) if q is not None]
    if inside:
        raise ValueError(f"{name}[{inside[0]}] carries orientations and the orientations "
                         "argument is given too; give them one way.")
    return demos, orientations


def orientation_paths(demos, quats, name, dt, n_points):
    """Checked orientations on the uniform grid the positions are resampled to.

    Parameters
    ----------
    demos : list of demonstrations
        Without orientations (:func:`split_orientations`).
    quats : list of (array-like of shape (n_samples, 4) or None)
        Unit quaternions in ROS order (x, y, z, w) (norms within 1e-3 of 1), one row per
        position of the demonstration; all None, or none None.
    name : str
        For error messages.
    dt : float or None
        Sampling step of demonstrations given without times (as ``PNDMP.fit``).
    n_points : int
        Samples of the uniform grid.

    Returns
    -------
    (times, paths) or None
        Lists of ndarray of shape (n_points,) (seconds from 0) and (n_points, 4) (unit,
        sign-continuous quaternions), one per demonstration; None when no demonstration
        carries orientations.

    Raises
    ------
    ValueError
        Orientations for some demonstrations only, of a shape other than (n_samples, 4), with
        another number of rows than positions, or not unit quaternions.
    """
    has = [q is not None for q in quats]
    if not any(has):
        return None
    if not all(has):
        raise ValueError(
            f"{name}[{has.index(False)}] must carry orientations like {name}"
            f"[{has.index(True)}], got none; give every positive demonstration orientations, "
            "or none.")
    times, paths = [], []
    for i, (demo, q) in enumerate(zip(demos, quats)):
        t = as_demonstration(demo, f"{name}[{i}]", dt=dt).times
        q = check_quaternions(q, f"{name}[{i}] orientations")
        if len(q) != len(t):
            raise ValueError(
                f"{name}[{i}] orientations must have one row per position, got {len(q)} rows "
                f"for {len(t)} positions.")
        times.append(np.linspace(0.0, t[-1], n_points))
        paths.append(resample_quaternions(t, q, n_points))
    return times, paths
