"""An oracle that knows the obstacle: a DMP with the obstacle-avoidance coupling term.

movement_primitives' ``DMP`` imitates the mean demonstration (positives resampled to
``n_points`` in normalised time and averaged), is configured with the task's start and goal,
and is rolled out with ``CouplingTermObstacleAvoidance2D`` / ``3D`` (Ijspeert et al. 2013,
eq. 2.22: an acceleration ``gamma R v theta exp(-beta theta)`` that turns the velocity away
from a point obstacle) at the obstacle's point. Its gain ``gamma`` is chosen by one rule for
every case: the smallest value on the grid 0, 10^0, 10^1, ..., 10^``max_decade``, refined by
``n_bisect`` bisection steps in log10 between the last failing and the first clearing value,
whose rollout the executor accepts (the oracle may query the collision checker: it knows the
obstacle). ``beta`` stays at the library's default ``20 / pi``.

movement_primitives is an optional dependency (the ``bench`` extra): it is imported when an
oracle is built, with an error naming the extra when it is missing.
"""
from __future__ import annotations

import time

import numpy as np

from pndmp_core.demonstration import demo_positions, resample_path

__all__ = ["OraclePlan", "mean_demonstration", "oracle_avoid"]


class OraclePlan:
    """A trajectory-like plan (``t`` (n,), ``position`` (n, n_dims)) of the oracle."""

    def __init__(self, t, position):
        self.t = np.asarray(t, float)
        self.position = np.asarray(position, float)


def _movement_primitives():
    try:
        from movement_primitives.dmp import (DMP, CouplingTermObstacleAvoidance2D,
                                             CouplingTermObstacleAvoidance3D)
    except ImportError as exc:
        raise ImportError("the obstacle oracle needs movement_primitives, the 'bench' extra: "
                          "pip install 'pndmp[bench]' (movement-primitives>=0.7, "
                          f"pytransform3d>=3.0); import failed: {exc}") from exc
    return DMP, CouplingTermObstacleAvoidance2D, CouplingTermObstacleAvoidance3D


def mean_demonstration(positives, n_points):
    """Mean of the positives resampled to ``n_points`` in normalised time.

    Returns
    -------
    times : ndarray of shape (n_points,)
        Over the positives' mean duration, s.
    positions : ndarray of shape (n_points, n_dims)
    """
    paths = [resample_path(demo_positions(d), n_points) for d in positives]
    durations = [float(np.asarray(d[0])[-1]) for d in positives
                 if isinstance(d, (tuple, list)) and len(d) == 2]
    duration = float(np.mean(durations)) if durations else 1.0
    return np.linspace(0.0, duration, n_points), np.mean(paths, axis=0)


def oracle_avoid(positives, start, goal, obstacle_point, executor, *, n_points=200,
                 n_weights_per_dim=30, max_decade=7, n_bisect=6, progress=None):
    """Plan with the coupling term, its gain chosen by the module's rule; execute it.

    Parameters
    ----------
    positives : sequence of (times, positions)
        Positive demonstrations (the DMP imitates their mean).
    start, goal : array-like of shape (n_dims,)
        The task (n_dims 2 or 3).
    obstacle_point : array-like of shape (n_dims,)
        The point obstacle of the coupling term.
    executor : Executor
        Judges each candidate (``execute(plan).success``).
    n_points : int, default=200
    n_weights_per_dim : int, default=30
        Basis functions of the DMP's forcing term per dimension.
    max_decade : int, default=7
        Largest gain tried on the coarse grid is ``10**max_decade``.
    n_bisect : int, default=6
        Bisection steps in log10(gamma) once a clearing gain is bracketed.
    progress : callable, optional
        Called as ``progress(gamma, outcome)`` after each evaluated gain.

    Returns
    -------
    dict
        ``success``, ``gamma``, ``plan`` (OraclePlan), ``outcome`` (the executor's), ``trials``
        (list of (gamma, min clearance, success)), ``wall_time`` (s), ``imitation_rmse``
        (rollout without coupling vs the mean demonstration, position units).
    """
    DMP, Coupling2D, Coupling3D = _movement_primitives()
    t0 = time.perf_counter()
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    point = np.asarray(obstacle_point, float)
    n_dims = start.shape[0]
    if n_dims not in (2, 3):
        raise ValueError(f"start must have 2 or 3 dimensions, got {n_dims}.")
    times, mean = mean_demonstration(positives, n_points)
    duration = float(times[-1])
    dmp = DMP(n_dims, execution_time=duration, dt=duration / (n_points - 1),
              n_weights_per_dim=n_weights_per_dim)
    dmp.imitate(times, mean)
    coupling_cls = Coupling2D if n_dims == 2 else Coupling3D

    def plan(gamma):
        dmp.configure(start_y=start, goal_y=goal)
        kwargs = {}
        if gamma > 0:
            ct = coupling_cls(point, gamma=gamma, fast=True) if n_dims == 2 \
                else coupling_cls(point, gamma=gamma)
            kwargs["coupling_term"] = ct
        t, y = dmp.open_loop(**kwargs)
        m = min(len(t), n_points)    # arange may give one sample more
        return OraclePlan(np.linspace(0.0, duration, n_points), resample_path(y[:m], n_points))

    trials, best = [], None

    def evaluate(gamma):
        nonlocal best
        p = plan(gamma)
        out = executor.execute(p)
        trials.append((float(gamma), float(out.min_clearance), bool(out.success)))
        if progress is not None:
            progress(float(gamma), out)
        if best is None or (out.success and not best[2].success) or (
                out.success == best[2].success and not out.success
                and out.min_clearance > best[2].min_clearance):
            best = (float(gamma), p, out)
        elif out.success and best[2].success and gamma < best[0]:
            best = (float(gamma), p, out)
        return out.success

    imitation = plan(0.0).position
    imitation_rmse = float(np.sqrt(np.mean(np.sum((imitation - mean) ** 2, axis=1))))
    lo = None
    hi = None
    for gamma in [0.0] + [10.0 ** k for k in range(max_decade + 1)]:
        if evaluate(gamma):
            hi = gamma
            break
        lo = gamma
    if hi is not None and hi > 0 and lo is not None and lo > 0:
        a, b = np.log10(lo), np.log10(hi)
        for _ in range(n_bisect):
            mid = 0.5 * (a + b)
            if evaluate(10.0 ** mid):
                b = mid
            else:
                a = mid
    gamma, p, out = best
    return dict(success=bool(out.success), gamma=gamma, plan=p, outcome=out, trials=trials,
                wall_time=time.perf_counter() - t0, imitation_rmse=imitation_rmse)
