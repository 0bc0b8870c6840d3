"""Continuity experiment (docs/method.md, 1.5 and 8.3): classic DMP vs GMR-DMP.

Definition (method 8.3): a method is *continuous* when the recovered trajectory changes
continuously as the target moves along a line. Set-up: both settings learn the 7 LASA
demonstrations of ``shape`` (Sshape by default, as in the reversibility experiment); the
start is fixed at their mean start and the goal is swept along a horizontal line through the
start's x coordinate, ``g(tau) = (y0_x + tau E, g0_y)``, ``tau`` in [-span, span] (E the
extent), so that ``g_x - y0_x`` changes sign in the middle of the sweep.

Reported per setting: the largest and median jump between neighbouring targets,
``RMSE(y_{j+1}, y_j) / |g_{j+1} - g_j|`` (a Lipschitz ratio, unit-free), where it occurs,
and the *mirror* indicator: whether the path's largest signed x-deviation from the straight
start-goal line has opposite signs at the two ends of the sweep (amplitude scaling multiplies
the x forcing by ``g_x - y0_x``, so the shape shrinks to a flat one and comes back mirrored as
it changes sign: continuous in the Lipschitz sense, since the forcing is linear in the goal,
but not shape-preserving; without scaling the shape keeps its side).
"""
from __future__ import annotations

import logging
import warnings

import numpy as np

from pndmp_core.datasets import load_lasa
from ._common import (model_seed, Progress, pyplot, rmse, save_figure, shape_of, start_run,
                      write_result)
from .reversibility import SETTINGS

__all__ = ["run_continuity"]

logger = logging.getLogger(__name__)


def run_continuity(out_dir, seed=0, repeats=None, *, shape="Sshape", n_targets=41, span=0.5,
                   n_components=16, n_points=200, plot=True, progress=None,
                   model_kwargs=None):
    """Run the continuity sweep; write ``continuity.json`` and a figure.

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
    repeats : ignored
    shape : str, default="Sshape"
    n_targets : int, default=41
        Goals along the line.
    span : float, default=0.5
        Half-length of the line, as a fraction of the extent.
    n_components, n_points, plot, progress, model_kwargs : see ``run_letters``.

    Returns
    -------
    dict
    """
    from pndmp_core.pndmp import PNDMP

    started, out_dir = start_run(out_dir)
    demos = load_lasa(shape, step=5)
    start = np.mean([p[0] for _, p in demos], axis=0)
    goal0 = np.mean([p[-1] for _, p in demos], axis=0)
    duration = float(np.mean([t[-1] for t, _ in demos]))
    stacked = np.concatenate([p for _, p in demos])
    extent = float(np.max(np.ptp(stacked, axis=0)))
    taus = np.linspace(-span, span, n_targets)
    goals = np.column_stack([start[0] + taus * extent, np.full(n_targets, goal0[1])])
    kwargs = dict(n_path_steps=1, path_tol=1e-6)
    kwargs.update(model_kwargs or {})
    results, paths_all = {}, {}
    with Progress(progress, len(SETTINGS) * n_targets, "continuity") as bar:
        for label, scaling in SETTINGS:
            model = PNDMP(n_components, amplitude_scaling=scaling, n_points=n_points,
                          random_state=model_seed(seed, 13), **kwargs)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model.fit(demos)
            paths = []
            for g in goals:
                paths.append(shape_of(model.generate(start, g, duration=duration,
                                                     n_points=n_points)))
                bar.update()
            paths = np.array(paths)
            steps = np.linalg.norm(np.diff(goals, axis=0), axis=1)
            jumps = np.array([rmse(paths[j + 1], paths[j]) for j in range(n_targets - 1)]) / steps
            j = int(np.argmax(jumps))
            # signed x-deviation from the straight start-goal line, at its largest magnitude
            u = np.linspace(0.0, 1.0, paths.shape[1])
            line = start[0] + u[None, :] * (goals[:, :1] - start[0])
            dev = paths[:, :, 0] - line
            extreme = dev[np.arange(n_targets), np.argmax(np.abs(dev), axis=1)]
            results[label] = dict(
                amplitude_scaling=scaling, max_jump=float(jumps.max()),
                median_jump=float(np.median(jumps)),
                max_jump_at_tau=float(0.5 * (taus[j] + taus[j + 1])),
                mirrored=bool(np.sign(extreme[0]) != np.sign(extreme[-1])),
                deviation_ends=[float(extreme[0]), float(extreme[-1])],
                jumps=jumps.tolist(), scaled_dims=np.asarray(model.scaled_dims_).tolist())
            paths_all[label] = paths
    figures = _plot(out_dir, demos, start, goals, paths_all) if plot else []
    rows = [[label, r["max_jump"], r["median_jump"], r["max_jump_at_tau"], r["mirrored"]]
            for label, r in results.items()]
    notes = [f"{label}: signed x-deviation at the two ends of the sweep "
             f"{r['deviation_ends'][0]:.3g} and {r['deviation_ends'][1]:.3g}"
             for label, r in results.items()]
    result = dict(seed=seed, shape=shape, n_targets=n_targets, span=span, extent=extent,
                  start=start, goals=goals, n_components=n_components, settings=results,
                  notes=notes,
                  table=dict(columns=["method", "max jump", "median jump", "at tau",
                                      "mirrored"], rows=rows),
                  figures=figures)
    return write_result(out_dir, "continuity", result, started)


def _plot(out_dir, demos, start, goals, paths_all):
    plt = pyplot()
    if plt is None:
        return []
    fig, axes = plt.subplots(1, len(paths_all), figsize=(4.2 * len(paths_all), 3.8),
                             squeeze=False)
    cmap = plt.get_cmap("coolwarm")
    for ax, (label, paths) in zip(axes[0], paths_all.items()):
        for _, p in demos:
            ax.plot(p[:, 0], p[:, 1], color="0.8", lw=0.8)
        for j, p in enumerate(paths):
            ax.plot(p[:, 0], p[:, 1], color=cmap(j / max(1, len(paths) - 1)), lw=0.8)
        ax.plot(goals[:, 0], goals[:, 1], "k.", ms=2)
        ax.plot(*start, "ko")
        ax.set_title(label)
        ax.set_aspect("equal")
    return [save_figure(fig, out_dir, "continuity.png")]
