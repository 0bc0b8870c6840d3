"""Extrapolation experiment (docs/method.md, 8.2; the paper's adjustment figure).

One letter (B by default) with its 10 positives and 2 seeded negatives (as in the letters
experiment) is fitted once along a lambda path (library defaults: 4 PNEM steps from 0 to
``negative_weight`` at the tight path tolerance), and the letter is recovered for a sweep of
the request-time lambda* from 0 through the trained top and beyond it (linear extrapolation
in the log-Euclidean chart, method 6.2), without refitting.

Smoothness of the sweep, with step ``h`` and recovered paths ``y(lambda)`` (position units):

- ``lipschitz``: ``RMSE(y(l + h), y(l)) / h`` (max and median), separately over the
  interpolated part (lambda* <= top) and the extrapolated part;
- ``curvature``: ``RMSE(y(l + h) - 2 y(l) + y(l - h)) / h^2`` (max and median): its spikes
  sit at the grid knots (the path is piecewise linear in the chart).

Also recorded: the distance to the negatives' deformed segments and to the nearest positive
along the sweep.
"""
from __future__ import annotations

import logging
import time
import warnings

import numpy as np

from ._common import (model_seed, Progress, pyplot, save_figure, shape_of, start_run, summary,
                      write_result)
from .letters import letter_task, trajectory_distances

__all__ = ["run_extrapolation"]

logger = logging.getLogger(__name__)


def _rms(a):
    return float(np.sqrt(np.mean(np.sum(a ** 2, axis=-1))))


def run_extrapolation(out_dir, seed=0, repeats=None, *, letter="B", negative_weight=0.5,
                      max_negative_weight=2.0, n_sweep=41, n_components=10, n_points=200,
                      data_dir=None, plot=True, progress=None, model_kwargs=None):
    """Run the extrapolation sweep; write ``extrapolation.json`` and figures.

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
    repeats : ignored
        (accepted so that every experiment takes the same command-line options).
    letter : str, default="B"
    negative_weight : float, default=0.5
        Top of the trained lambda path.
    max_negative_weight : float, default=2.0
        End of the sweep (extrapolated beyond ``negative_weight``).
    n_sweep : int, default=41
        Number of lambda* values, uniform from 0 to ``max_negative_weight``.
    n_components, n_points, data_dir, plot, progress, model_kwargs : see ``run_letters``.

    Returns
    -------
    dict
    """
    from pndmp_core.pndmp import PNDMP

    started, out_dir = start_run(out_dir)
    task = letter_task(letter, seed=seed, data_dir=data_dir)
    kwargs = dict(max_negative_weight=max_negative_weight)
    kwargs.update(model_kwargs or {})
    t0 = time.perf_counter()
    model = PNDMP(n_components, negative_weight=negative_weight, n_points=n_points,
                  random_state=model_seed(seed, ord(letter[0]), 0), **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(task["positives"], task["negatives"])
    fit_time = time.perf_counter() - t0
    lambdas = np.linspace(0.0, max_negative_weight, n_sweep)
    paths, dists = [], []
    with Progress(progress, n_sweep, "extrapolation") as bar:
        for lam in lambdas:
            traj = model.generate(task["start"], task["goal"], duration=task["duration"],
                                  n_points=n_points, negative_weight=float(lam))
            y = shape_of(traj)
            paths.append(y)
            dists.append(trajectory_distances(y, task))
            bar.update()
    paths = np.array(paths)
    h = float(lambdas[1] - lambdas[0])
    first = np.array([_rms(paths[i + 1] - paths[i]) for i in range(n_sweep - 1)]) / h
    second = np.array([_rms(paths[i + 1] - 2 * paths[i] + paths[i - 1])
                       for i in range(1, n_sweep - 1)]) / h ** 2
    mid_first = 0.5 * (lambdas[1:] + lambdas[:-1])
    inside = mid_first <= negative_weight + 1e-12
    smooth = dict(
        step=h,
        lipschitz_interpolated=summary(first[inside]),
        lipschitz_extrapolated=summary(first[~inside]),
        curvature=summary(second),
        curvature_argmax_lambda=float(lambdas[1:-1][int(np.argmax(second))]),
        knots=np.asarray(model.path_.negative_weights).tolist(),
        lipschitz=first.tolist(), curvature_values=second.tolist())
    sweep = dict(negative_weight=lambdas.tolist(),
                 neg_segment=[d["neg_segment"] for d in dists],
                 pos_nearest=[d["pos_nearest"] for d in dists],
                 goal_error=[float(np.linalg.norm(p[-1] - task["goal"])) for p in paths])
    figures = _plot(out_dir, task, lambdas, paths, sweep, negative_weight) if plot else []
    rows = [[f"{lam:.2f}", sweep["neg_segment"][i], sweep["pos_nearest"][i]]
            for i, lam in enumerate(lambdas) if i % max(1, (n_sweep - 1) // 8) == 0]
    stalled = [bool(f.stalled_) for f in model.fits_]
    notes = [f"lambda path knots {smooth['knots']}; fits stalled: {stalled}",
             f"RMSE change per unit lambda*: max {smooth['lipschitz_interpolated']['max']:.3g} "
             f"on the trained part, max {smooth['lipschitz_extrapolated']['max']:.3g} beyond "
             "it (zero when the last path segment did not move: extrapolating a zero slope)",
             f"largest second difference at lambda* = {smooth['curvature_argmax_lambda']:.3g}"]
    result = dict(seed=seed, letter=letter, negative_weight=negative_weight,
                  max_negative_weight=max_negative_weight, n_components=n_components,
                  fit_time_s=fit_time, smoothness=smooth, sweep=sweep,
                  path_stalled=stalled, notes=notes,
                  table=dict(columns=["lambda*", "d_neg_seg", "d_pos_near"], rows=rows),
                  figures=figures)
    return write_result(out_dir, "extrapolation", result, started)


def _plot(out_dir, task, lambdas, paths, sweep, top):
    plt = pyplot()
    if plt is None:
        return []
    from .letters import _draw_task

    fig, axes = plt.subplots(1, 2, figsize=(9.5, 3.8), constrained_layout=True)
    ax = axes[0]
    _draw_task(ax, task)
    cmap = plt.get_cmap("viridis")
    for lam, p in zip(lambdas, paths):
        ax.plot(p[:, 0], p[:, 1], color=cmap(lam / lambdas[-1]), lw=0.9)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, lambdas[-1]))
    fig.colorbar(sm, ax=ax, label="lambda*")
    ax.set_title("recovered letter vs lambda*")
    ax = axes[1]
    ax.plot(lambdas, sweep["neg_segment"], label="to negatives (segment)")
    ax.plot(lambdas, sweep["pos_nearest"], label="to nearest positive")
    ax.axvline(top, color="0.5", ls=":", label="trained top")
    ax.set_xlabel("lambda*")
    ax.set_ylabel("RMSE")
    ax.legend(fontsize=8)
    return [save_figure(fig, out_dir, "extrapolation.png")]
