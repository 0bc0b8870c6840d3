"""Obstacle experiment (docs/method.md, 8.4): DAgger with an unmodelled circular obstacle, in 2-D.

Task: ``n_positives`` demonstrations from (0, 0) to (10, 0) in 2 s that bulge alternately
up and down (``y = h sin(pi u)``, ``h = +-(2 + 0.3 N(0, 1))`` from the seed, minimum-jerk
progress ``u``), i.e. positives that pass the obstacle on both sides in equal numbers. The
recovered path at lambda = 0 runs between the two groups, straight through the obstacle.
Four cases place a circle (centre, radius) on that path; the executor is
:class:`pndmp_core.dagger.CircleObstacleExecutor` (segment-exact collision check, required
clearance ``margin``), which returns contacts and the informative negative.

Each case runs :func:`pndmp_core.dagger.dagger` (at most ``max_iter`` rollouts, shape bound
``shape_bound`` on the RMSE to the nearest positive) for several variants, to measure the
choices docs/method.md, sections 4 and 7, leave open:

- ``informative``: informative negatives, posterior weights, no covariance cap (headline);
- ``informative+cap``: the same with the library's covariance cap c = 0.25;
- ``density``: informative negatives with the MM variant's density weights, no cap;
- ``executed``: the executed path itself as the negative (method 7.2: it should barely move);
- ``no-trust-region``: informative negatives without the trust region (method 4.5: positives on
  both sides with a negative between them threw the prototype's path far away).

The argument of method 7.2 (a negative equal to the model's own output) is measured directly
(``own_output_negative``): for K = 1, 3, 6, the lambda = 0 plan is added as the only negative
at lambda = 0.6 and the change of the GMR mean of the forcing term is reported in standard
deviations of the GMR (Mahalanobis, max and mean over the phase grid), with the largest
change of the recovered path.

Reported per case and variant: success, iterations, final minimum clearance, shape RMSE, and
per iteration: success, first contact, minimum clearance, shape RMSE, wall time.
"""
from __future__ import annotations

import logging
import warnings

import numpy as np

from pndmp_core.dagger import dagger

from .executors import CircleObstacleExecutor
from ._common import (EXPERIMENT_MODEL, model_seed, Progress, pyplot, save_figure, shape_of,
                      start_run, summary, write_result)

__all__ = ["CASES", "VARIANTS", "obstacle_task", "run_obstacle2d"]

logger = logging.getLogger(__name__)

CASES = (((5.0, 0.0), 1.0), ((4.0, 0.3), 1.0), ((6.0, -0.3), 1.0), ((3.0, 0.0), 0.8))
"""(centre, radius) of the obstacle in each case."""

VARIANTS = {
    "informative": (dict(covariance_cap=None, negative_weighting="posterior"),
                    dict(negative="informative")),
    "informative+cap": (dict(covariance_cap=0.25, negative_weighting="posterior"),
                        dict(negative="informative")),
    "density": (dict(covariance_cap=None, negative_weighting="density"),
                dict(negative="informative")),
    "executed": (dict(covariance_cap=None, negative_weighting="posterior"),
                 dict(negative="executed")),
    "no-trust-region": (dict(covariance_cap=None, negative_weighting="posterior",
                             trust_region=None), dict(negative="informative")),
}
"""Variant name -> (PNDMP settings, dagger settings)."""

START = np.array([0.0, 0.0])
GOAL = np.array([10.0, 0.0])


def obstacle_task(seed=0, n_positives=8, n_points=200, duration=2.0):
    """Positives passing on both sides (see the module docstring): list of (times, positions)."""
    rng = np.random.default_rng(model_seed(seed, 21))
    x = np.linspace(0.0, 1.0, n_points)
    u = x ** 3 * (10.0 - 15.0 * x + 6.0 * x ** 2)
    demos = []
    for i in range(n_positives):
        h = (1.0 if i % 2 == 0 else -1.0) * (2.0 + 0.3 * rng.standard_normal())
        demos.append((duration * x, np.column_stack([START[0] + (GOAL[0] - START[0]) * u,
                                                     h * np.sin(np.pi * u)])))
    return demos


def fit_pndmp(positives, *, negative_weight, n_components, seed, n_points, model_kwargs):
    """The PNDMP model of the obstacle task (positives only; DAgger adds the negatives)."""
    from pndmp_core.pndmp import PNDMP

    kwargs = dict(EXPERIMENT_MODEL)
    kwargs.update(model_kwargs or {})
    model = PNDMP(n_components, negative_weight=negative_weight, n_points=n_points,
                  random_state=model_seed(seed, 22), **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return model.fit(positives)


def iteration_rows(result):
    """JSON-able per-iteration records of a DaggerResult."""
    rows = []
    for it in result.iterations:
        rows.append(dict(iteration=it.iteration, success=it.success,
                         first_contact=None if it.first_contact is None
                         else np.asarray(it.first_contact).tolist(),
                         min_clearance=it.min_clearance, shape_rmse=it.shape_rmse,
                         wall_time_s=it.wall_time, negative_weight=it.negative_weight))
    return rows


def _gmr_mean_cov(model, s, negative_weight):
    from pndmp_core.gmr import gmr_predict

    p = model.path_.at(negative_weight)
    d = model.n_dims_
    return gmr_predict(p.weights, p.means, p.covariances, s[:, None], [0],
                       list(range(1, d + 1)))


def own_output_negative(positives, *, negative_weight=0.6, seed=0, n_points=200,
                        components=(1, 3, 6)):
    """How far a negative equal to the plan moves the GMR mean (method 7.2)."""
    from pndmp_core.dmp import phase

    out = {}
    for k in components:
        model = fit_pndmp(positives, negative_weight=negative_weight, n_components=k,
                          seed=seed, n_points=n_points, model_kwargs=VARIANTS["informative"][0])
        plan = model.generate(START, GOAL)
        end = len(shape_of(plan))
        x = np.linspace(0.0, 1.0, n_points)
        s = phase(x, model.settings_.alpha_s)
        mean0, cov0 = _gmr_mean_cov(model, s, negative_weight)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model.partial_fit(negatives=[(plan.t[:end], plan.position[:end])])
        mean1, _ = _gmr_mean_cov(model, s, negative_weight)
        diff = mean1 - mean0
        chol = np.linalg.cholesky(cov0)
        z = np.linalg.solve(chol, diff[..., None])[..., 0]
        maha = np.sqrt(np.sum(z ** 2, axis=1))
        after = shape_of(model.generate(START, GOAL))
        out[str(k)] = dict(gmr_mean_change_max_std=float(maha.max()),
                           gmr_mean_change_mean_std=float(maha.mean()),
                           path_change_max=float(np.max(np.linalg.norm(
                               after - shape_of(plan), axis=1))))
    return out


def run_obstacle2d(out_dir, seed=0, repeats=None, *, n_positives=8, cases=CASES,
                   variants=tuple(VARIANTS), negative_weight=0.6, n_components=8,
                   max_iter=8, margin=0.1, push=0.5, window=30, shape_bound=1.5,
                   n_points=200, sensitivity=((6, 8, 10), (30, 50)), plot=True,
                   progress=None):
    """Run DAgger on the obstacle cases; write ``obstacle2d.json`` and figures.

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
        Seeds the positives and the mixtures.
    repeats : ignored
    n_positives : int, default=8
    cases : sequence of ((x, y), radius), default=CASES
    variants : sequence of str, default=all of VARIANTS
        The first one is the headline (figure, summary).
    negative_weight : float, default=0.6
        lambda (the prototype's value, method section 7).
    n_components : int, default=8
    max_iter : int, default=8
    margin : float, default=0.1
        Required clearance of the executor, position units.
    push, window : informative negative settings (:func:`pndmp_core.dagger.informative_negative`).
    shape_bound : float, default=1.5
        Largest RMSE to the nearest positive (0.75 of the bulge height 2).
    sensitivity : (components, windows) or None
        Also run the headline variant on every case for each number of components and
        window half-width in this grid (how robust the headline numbers are); None skips it.
    n_points, plot, progress : see ``run_letters``.

    Returns
    -------
    dict
    """
    started, out_dir = start_run(out_dir)
    positives = obstacle_task(seed, n_positives, n_points)
    per_variant, rows, finals = {}, [], {}
    n_grid = len(sensitivity[0]) * len(sensitivity[1]) if sensitivity else 0
    grid = {}
    with Progress(progress, (len(variants) + n_grid) * len(cases), "obstacle2d") as bar:
        for name in variants:
            model_kwargs, dagger_kwargs = VARIANTS[name]
            case_results = []
            for center, radius in cases:
                model = fit_pndmp(positives, negative_weight=negative_weight,
                                  n_components=n_components, seed=seed, n_points=n_points,
                                  model_kwargs=model_kwargs)
                executor = CircleObstacleExecutor(center, radius, margin=margin, push=push,
                                                  window=window)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    res = dagger(model, START, GOAL, executor, max_iter=max_iter,
                                 shape_bound=shape_bound, positives_for_shape=positives,
                                 **dagger_kwargs)
                last = res.iterations[-1]
                case_results.append(dict(
                    center=list(center), radius=radius, success=res.success,
                    status=res.status, n_iter=res.n_iter, min_clearance=last.min_clearance,
                    shape_rmse=last.shape_rmse, iterations=iteration_rows(res)))
                finals[(name, center, radius)] = [shape_of(it.trajectory)
                                                  for it in res.iterations]
                bar.update()
            solved = [c for c in case_results if c["success"]]
            per_variant[name] = dict(
                model_settings={**EXPERIMENT_MODEL, **model_kwargs}, dagger=dagger_kwargs,
                n_solved=len(solved), n_cases=len(cases),
                iterations_solved=summary([c["n_iter"] for c in solved]),
                final_clearance=summary([c["min_clearance"] for c in case_results]),
                final_shape_rmse=summary([c["shape_rmse"] for c in case_results]),
                wall_time_per_iteration_s=summary(
                    [it["wall_time_s"] for c in case_results for it in c["iterations"]]),
                cases=case_results)
            v = per_variant[name]
            rows.append([name, f"{v['n_solved']}/{v['n_cases']}",
                         v["iterations_solved"]["mean"], v["final_clearance"]["mean"],
                         v["final_shape_rmse"]["mean"], v["wall_time_per_iteration_s"]["mean"]])
        if sensitivity:
            model_kwargs, dagger_kwargs = VARIANTS[variants[0]]
            for k in sensitivity[0]:
                for w in sensitivity[1]:
                    statuses = []
                    for center, radius in cases:
                        model = fit_pndmp(positives, negative_weight=negative_weight,
                                          n_components=k, seed=seed, n_points=n_points,
                                          model_kwargs=model_kwargs)
                        executor = CircleObstacleExecutor(center, radius, margin=margin,
                                                          push=push, window=w)
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            res = dagger(model, START, GOAL, executor, max_iter=max_iter,
                                         shape_bound=shape_bound, positives_for_shape=positives,
                                         **dagger_kwargs)
                        statuses.append(res.status)
                        bar.update()
                    grid[f"K={k}, window={w}"] = dict(
                        n_components=k, window=w, statuses=statuses,
                        n_solved=sum(s == "success" for s in statuses))
    own = own_output_negative(positives, negative_weight=negative_weight, seed=seed,
                              n_points=n_points)
    figures = _plot(out_dir, positives, cases, variants, finals, per_variant) if plot else []
    headline = per_variant[variants[0]]
    notes = [f"{name}: " + ", ".join(f"{c['status']} after {c['n_iter']}"
                                     for c in per_variant[name]["cases"])
             for name in variants]
    notes += [f"own output as the only negative, K = {k}: GMR mean moved "
              f"{v['gmr_mean_change_max_std']:.3g} std at most "
              f"({v['gmr_mean_change_mean_std']:.3g} on average), path by at most "
              f"{v['path_change_max']:.3g}" for k, v in own.items()]
    if grid:
        notes.append(f"sensitivity of '{variants[0]}' (solved of {len(cases)}): " + "; ".join(
            f"{key}: {g['n_solved']}" for key, g in grid.items()))
    result = dict(seed=seed, n_positives=n_positives, negative_weight=negative_weight,
                  n_components=n_components, max_iter=max_iter, margin=margin, push=push,
                  window=window, shape_bound=shape_bound, headline=variants[0],
                  all_solved=headline["n_solved"] == headline["n_cases"],
                  variants=per_variant, own_output_negative=own, sensitivity=grid,
                  notes=notes,
                  table=dict(columns=["variant", "solved", "iterations (solved)",
                                      "final clearance", "shape RMSE", "s / iteration"],
                             rows=rows),
                  figures=figures)
    return write_result(out_dir, "obstacle2d", result, started)


def _plot(out_dir, positives, cases, variants, finals, per_variant):
    plt = pyplot()
    if plt is None:
        return []
    fig, axes = plt.subplots(len(variants), len(cases),
                             figsize=(3.2 * len(cases), 2.2 * len(variants)), squeeze=False)
    cmap = plt.get_cmap("plasma")
    for i, name in enumerate(variants):
        for j, (center, radius) in enumerate(cases):
            ax = axes[i][j]
            for _, p in positives:
                ax.plot(p[:, 0], p[:, 1], color="0.8", lw=0.7)
            ax.add_patch(plt.Circle(center, radius, color="tab:red", alpha=0.35))
            plans = finals[(name, center, radius)]
            for k, p in enumerate(plans):
                last = k == len(plans) - 1
                ax.plot(p[:, 0], p[:, 1], color="k" if last else cmap(k / max(1, len(plans))),
                        lw=1.6 if last else 0.8)
            case = per_variant[name]["cases"][j]
            ax.set_title(f"{name}: {case['status']} ({case['n_iter']})", fontsize=8)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
    return [save_figure(fig, out_dir, "obstacle2d.png")]
