"""The forms a demonstration may take, and their one parser.

Every estimator (``PNDMP.fit``, ``TLFSD.fit``), the DAgger loop and the experiments accept a
demonstration as any of:

- an array of shape (n_samples, n_dims), sampled uniformly (step ``dt``, or 1 s in all);
- a tuple ``(times (n_samples,), positions (n_samples, n_dims))``, times in seconds;
- a mapping with ``"positions"`` and optionally ``"times"``, ``"start"``, ``"goal"``;
- a :class:`~pndmp_core.trajectory.Trajectory` (what ``generate`` returns): its nominal part
  up to ``end_index`` (the settling tail is left out) with its requested start and goal.

``start`` and ``goal`` default to the first and last positions. A failed rollout used as a
negative should carry its *planned* goal (docs/method.md, 7.1: the negative's force profile is
extracted with the rollout's own start, goal and duration); a path that stops short of the
goal would otherwise be read as a motion to wherever it stopped.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .validation import check_array, check_shape

__all__ = ["Demonstration", "as_demonstration", "demo_positions", "resample_path"]


@dataclass(frozen=True)
class Demonstration:
    """A validated demonstration.

    Attributes
    ----------
    times : ndarray of shape (n_samples,)
        Seconds from 0, strictly increasing.
    positions : ndarray of shape (n_samples, n_dims)
    start, goal : ndarray of shape (n_dims,)
    """

    times: np.ndarray
    positions: np.ndarray
    start: np.ndarray
    goal: np.ndarray

    @property
    def duration(self):
        """Duration in seconds."""
        return float(self.times[-1])


def _parts(demo):
    """(times or None, positions, start or None, goal or None) of any accepted form."""
    if isinstance(demo, Mapping):
        if "positions" not in demo:
            raise ValueError(
                f"a demonstration mapping must have a 'positions' entry, got keys "
                f"{sorted(demo)}.")
        return demo.get("times"), demo["positions"], demo.get("start"), demo.get("goal")
    if hasattr(demo, "position") and hasattr(demo, "t"):
        end = int(getattr(demo, "end_index", -1))
        stop = None if end < 0 else end + 1
        return (np.asarray(demo.t)[:stop], np.asarray(demo.position)[:stop],
                getattr(demo, "start", None), getattr(demo, "goal", None))
    if isinstance(demo, tuple) and len(demo) == 2:
        return demo[0], demo[1], None, None
    return None, demo, None, None


def as_demonstration(demo, name="demonstration", *, dt=None, min_samples=2):
    """Validate a demonstration in any accepted form.

    Parameters
    ----------
    demo : array, tuple, mapping or Trajectory
        See the module docstring.
    name : str
        Used in error messages, e.g. ``"positives[3]"``.
    dt : float or None
        Sampling step of a demonstration given without times; None means 1 s in all.
    min_samples : int, default=2

    Returns
    -------
    Demonstration

    Raises
    ------
    ValueError
        Too few samples, NaN/inf, times that do not match the positions or do not increase,
        start/goal of the wrong shape.
    """
    times, positions, start, goal = _parts(demo)
    positions = check_array(positions, name if times is None else f"{name} positions",
                            ndim=2, min_rows=min_samples)
    n_samples, n_dims = positions.shape
    if times is None:
        step = 1.0 / (n_samples - 1) if dt is None else float(dt)
        times = np.arange(n_samples) * step
    else:
        times = check_array(times, f"{name} times", ndim=1, min_rows=min_samples)
        if len(times) != n_samples:
            raise ValueError(
                f"{name} times must have one entry per position, got {len(times)} times for "
                f"{n_samples} positions."
            )
        if np.any(np.diff(times) <= 0):
            raise ValueError(f"{name} times must increase strictly, got a non-increasing step.")
        times = times - times[0]
    start = positions[0].copy() if start is None else check_shape(
        check_array(start, f"{name} start", ndim=1), (n_dims,), f"{name} start")
    goal = positions[-1].copy() if goal is None else check_shape(
        check_array(goal, f"{name} goal", ndim=1), (n_dims,), f"{name} goal")
    return Demonstration(times, positions, start, goal)


def demo_positions(demo):
    """Positions (n_samples, n_dims) of a demonstration in any accepted form (no copy)."""
    return np.asarray(_parts(demo)[1], dtype=float)


def resample_path(path, n_samples):
    """Resample a path (M, D) to ``n_samples`` points, linear in normalised time.

    Used to compare paths of different lengths sample by sample (shape errors, distances);
    returns ``path`` itself (as a float array) when it already has ``n_samples`` points.
    """
    path = np.asarray(path, dtype=float)
    m = path.shape[0]
    if m == n_samples:
        return path
    x_old = np.linspace(0.0, 1.0, m)
    x_new = np.linspace(0.0, 1.0, n_samples)
    return np.column_stack([np.interp(x_new, x_old, path[:, d]) for d in range(path.shape[1])])
