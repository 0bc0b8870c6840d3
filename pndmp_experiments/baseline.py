"""Baseline experiment (method 8.6): TLFSD against PNDMP with the same positives and negatives.

Two tasks, one table:

- ``obstacle2d``: the four cases of :mod:`.obstacle2d`; each method runs its own DAgger loop
  with the same executor (informative negatives; TLFSD refits its failure GMM on them, PNDMP
  refits by PNEM with the headline variant's settings). *success*: a collision-free rollout
  within ``max_iter`` and the shape bound; *clearance*: the final minimum clearance to the
  obstacle.
- ``letters``: the letters of :mod:`.letters` with their 10 positives and 2 seeded negatives.
  *clearance*: the mean RMSE to the negatives over their deformed segments; *success*: that
  clearance is larger than the same method's without negatives (PNDMP at lambda = 0, TLFSD
  without a failure model).

For both: *shape error* is the RMSE to the nearest positive, *goal error* the distance of the
last point (x = 1) to the goal, *jerk* the mean squared jerk (finite differences of the
positions, units^2/s^6), and *time per request* the median wall time of ``generate`` on the
final model (PNDMP: GMR and a linear recurrence; TLFSD: GMR and a dense Cholesky solve).
"""
from __future__ import annotations

import logging
import time
import warnings

import numpy as np

from pndmp_core.dagger import dagger

from .executors import CircleObstacleExecutor
from ._common import (EXPERIMENT_MODEL, jerk_cost, model_seed, Progress, pyplot, rmse, save_figure,
                      shape_of, start_run, summary, write_result)
from .letters import LETTERS, letter_task, trajectory_distances
from .obstacle2d import CASES, GOAL, START, VARIANTS, fit_pndmp, obstacle_task

__all__ = ["run_baseline"]

logger = logging.getLogger(__name__)

METHODS = ("PNDMP", "TLFSD")


def _request_time(model, start, goal, duration, n_repeat=5):
    times = []
    for _ in range(n_repeat):
        t0 = time.perf_counter()
        model.generate(start, goal, duration=duration)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def _metrics(traj, goal, positives):
    y = shape_of(traj)
    t = np.asarray(traj.t, dtype=float)[: len(y)]
    return dict(shape_error=min(rmse(y, p) for _, p in positives),
                goal_error=float(np.linalg.norm(y[-1] - goal)), jerk=jerk_cost(t, y))


def _tlfsd(positives, negatives, n_components, seed, n_points, tlfsd_kwargs):
    from .tlfsd import TLFSD

    model = TLFSD(n_components, n_points=n_points, random_state=seed, **(tlfsd_kwargs or {}))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return model.fit(positives, negatives)


def run_baseline(out_dir, seed=0, repeats=None, *, letters=LETTERS, cases=CASES,
                 obstacle_components=8, letter_components=10, negative_weight_obstacle=0.6,
                 negative_weight_letters=0.5, max_iter=8, margin=0.1, shape_bound=1.5,
                 n_points=200, data_dir=None, plot=True, progress=None, tlfsd_kwargs=None):
    """Run the TLFSD vs PNDMP comparison; write ``baseline.json`` and a figure.

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
    repeats : ignored
    letters, cases : the letters and obstacle cases compared.
    obstacle_components, letter_components : int
        Mixture components of both methods (success GMM for TLFSD) per task.
    negative_weight_obstacle, negative_weight_letters : float
        PNDMP's lambda per task (TLFSD uses its own ``failure_weight``, default 1).
    max_iter, margin, shape_bound : DAgger settings (see ``run_obstacle2d``).
    n_points, data_dir, plot, progress : see ``run_letters``.
    tlfsd_kwargs : dict, optional
        Extra :class:`pndmp_experiments.tlfsd.TLFSD` settings.

    Returns
    -------
    dict
    """
    from pndmp_core.pndmp import PNDMP

    started, out_dir = start_run(out_dir)
    records = []
    drawings = {}
    positives = obstacle_task(seed, 8, n_points)
    # both methods get the headline variant's negatives (informative: TLFSD cannot take the
    # target loop's replaced negatives)
    pn_model_kwargs, dagger_kwargs = VARIANTS["informative"]
    with Progress(progress, 2 * len(cases) + 2 * len(letters), "baseline") as bar:
        for center, radius in cases:
            for method in METHODS:
                if method == "PNDMP":
                    model = fit_pndmp(positives, negative_weight=negative_weight_obstacle,
                                      n_components=obstacle_components, seed=seed,
                                      n_points=n_points, model_kwargs=pn_model_kwargs)
                else:
                    model = _tlfsd(positives, (), obstacle_components, model_seed(seed, 22),
                                   n_points, tlfsd_kwargs)
                executor = CircleObstacleExecutor(center, radius, margin=margin)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    res = dagger(model, START, GOAL, executor, max_iter=max_iter,
                                 shape_bound=shape_bound, positives_for_shape=positives,
                                 **dagger_kwargs)
                final = res.iterations[-1].trajectory
                rec = dict(task="obstacle2d", case=f"({center[0]:g}, {center[1]:g}) r={radius:g}",
                           method=method, success=res.success, status=res.status,
                           n_iter=res.n_iter, clearance=res.iterations[-1].min_clearance,
                           time_per_request_s=_request_time(model, START, GOAL, None),
                           wall_time_s=float(sum(it.wall_time for it in res.iterations)))
                rec.update(_metrics(final, GOAL, positives))
                records.append(rec)
                drawings[("obstacle2d", rec["case"], method)] = (shape_of(final), center, radius)
                bar.update()
        for letter in letters:
            task = letter_task(letter, seed=seed, data_dir=data_dir)
            rs = model_seed(seed, ord(letter[0]), 0)
            req = dict(duration=task["duration"])
            for method in METHODS:
                if method == "PNDMP":
                    kwargs = dict(EXPERIMENT_MODEL)
                    model = PNDMP(letter_components, negative_weight=negative_weight_letters,
                                  n_points=n_points, random_state=rs, **kwargs)
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        model.fit(task["positives"], task["negatives"])
                    plain = model.generate(task["start"], task["goal"], negative_weight=0.0,
                                           **req)
                else:
                    model = _tlfsd(task["positives"], task["negatives"], letter_components,
                                   rs, n_points, tlfsd_kwargs)
                    plain = model.generate(task["start"], task["goal"], negative_weight=0.0,
                                           **req)
                traj = model.generate(task["start"], task["goal"], **req)
                d = trajectory_distances(shape_of(traj), task)
                d_plain = trajectory_distances(shape_of(plain), task)
                rec = dict(task="letters", case=letter, method=method,
                           success=d["neg_segment"] > d_plain["neg_segment"],
                           clearance=d["neg_segment"],
                           clearance_without_negatives=d_plain["neg_segment"],
                           time_per_request_s=_request_time(model, task["start"], task["goal"],
                                                            task["duration"]))
                rec.update(_metrics(traj, task["goal"], task["positives"]))
                records.append(rec)
                drawings[("letters", letter, method)] = (shape_of(traj), task, None)
                bar.update()
    summary_rows = []
    for task_name in ("obstacle2d", "letters"):
        for method in METHODS:
            recs = [r for r in records if r["task"] == task_name and r["method"] == method]
            summary_rows.append([
                task_name, method, f"{sum(r['success'] for r in recs)}/{len(recs)}",
                summary([r["clearance"] for r in recs])["mean"],
                summary([r["shape_error"] for r in recs])["mean"],
                summary([r["goal_error"] for r in recs])["mean"],
                summary([r["jerk"] for r in recs])["mean"],
                1e3 * summary([r["time_per_request_s"] for r in recs])["mean"]])
    columns = ["task", "method", "success", "clearance", "shape error", "goal error", "jerk",
               "ms / request"]
    figures = _plot(out_dir, drawings, positives, cases, letters, seed, data_dir) if plot else []
    result = dict(seed=seed, letters=list(letters), cases=[list(c) + [r] for c, r in cases],
                  records=records, table=dict(columns=columns, rows=summary_rows),
                  detail=dict(columns=["task", "case", "method", "success", "clearance",
                                       "shape error", "goal error", "jerk", "ms / request"],
                              rows=[[r["task"], r["case"], r["method"], r["success"],
                                     r["clearance"], r["shape_error"], r["goal_error"],
                                     r["jerk"], 1e3 * r["time_per_request_s"]]
                                    for r in records]),
                  figures=figures)
    return write_result(out_dir, "baseline", result, started)


def _plot(out_dir, drawings, positives, cases, letters, seed, data_dir):
    plt = pyplot()
    if plt is None:
        return []
    from .letters import _draw_task

    n = max(len(cases), len(letters))
    fig, axes = plt.subplots(2, n, figsize=(3.0 * n, 5.6), squeeze=False)
    colors = dict(PNDMP="tab:green", TLFSD="tab:purple")
    for j, (center, radius) in enumerate(cases):
        ax = axes[0][j]
        for _, p in positives:
            ax.plot(p[:, 0], p[:, 1], color="0.8", lw=0.7)
        ax.add_patch(plt.Circle(center, radius, color="tab:red", alpha=0.35))
        case = f"({center[0]:g}, {center[1]:g}) r={radius:g}"
        for method in METHODS:
            y = drawings[("obstacle2d", case, method)][0]
            ax.plot(y[:, 0], y[:, 1], color=colors[method], lw=1.3, label=method)
        ax.set_aspect("equal")
        ax.set_title(case, fontsize=8)
    axes[0][0].legend(fontsize=7)
    for j, letter in enumerate(letters):
        ax = axes[1][j]
        task = drawings[("letters", letter, METHODS[0])][1]
        _draw_task(ax, task)
        for method in METHODS:
            y = drawings[("letters", letter, method)][0]
            ax.plot(y[:, 0], y[:, 1], color=colors[method], lw=1.3)
        ax.set_title(letter)
    for row in axes:
        for ax in row:
            if not ax.has_data():
                ax.axis("off")
    return [save_figure(fig, out_dir, "baseline.png")]
