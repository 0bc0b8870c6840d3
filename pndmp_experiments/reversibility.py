"""Reversibility experiment (docs/method.md, 1.5 and 8.3): classic DMP vs GMR-DMP.

Definition (method 8.3): a method is *reversible* when the trajectories S2 that it recovers from
demonstrations S1, for the same starts and goals as S1, give back S1.

Set-up: the base shape is the first LASA demonstration of ``shape`` (Sshape by default: its
start-to-goal displacement is 0.8 and 1.0 of its extent in x and y, so no copy falls below
the scaling threshold in either dimension). ``n_pairs`` starts and goals are drawn uniformly
from two discs (radius ``region`` times the extent) around the base start and goal; S1_i is
the base mapped by the per-dimension affine map that sends the base start and goal to start_i
and goal_i (the transformation amplitude scaling is invariant to). Both settings learn from
S1 and recover every (start_i, goal_i):

- classic DMP: ``PNDMP(amplitude_scaling=True)``, expected reversible;
- GMR-DMP: ``PNDMP(amplitude_scaling=False)``, expected not reversible.

The error is the RMSE between S2_i and S1_i divided by the base extent (mean and max over
i), both up to x = 1. Its floor is the model's own reproduction error of the base alone
(``floor``: fit on the base, recover its start and goal), mostly the goal error at x = 1 of
the slowly converging LASA ends; 16 components keep that floor near 3 % (8 give 11 %).
"""
from __future__ import annotations

import logging
import warnings

import numpy as np

from pndmp_core.datasets import load_lasa
from ._common import (model_seed, Progress, pyplot, rmse, save_figure, shape_of, start_run,
                      write_result)

__all__ = ["affine_copies", "run_reversibility"]

logger = logging.getLogger(__name__)

SETTINGS = (("classic DMP (scaling on)", True), ("GMR-DMP (scaling off)", False))


def affine_copies(base, starts, goals):
    """Per-dimension affine copies of ``base`` (M, D) from its start/goal to each pair.

    ``y_i = start_i + (base - base_0) * (goal_i - start_i) / (base_end - base_0)``, per
    dimension; returns (n_pairs, M, D).
    """
    base = np.asarray(base, dtype=float)
    a = (np.asarray(goals) - np.asarray(starts)) / (base[-1] - base[0])
    return np.asarray(starts)[:, None, :] + (base - base[0])[None] * a[:, None, :]


def _disc(rng, n, center, radius):
    ang = rng.uniform(0, 2 * np.pi, n)
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    return center + np.column_stack([r * np.cos(ang), r * np.sin(ang)])


def run_reversibility(out_dir, seed=0, repeats=None, *, shape="Sshape", n_pairs=8,
                      region=0.15, n_components=16, n_points=200, plot=True, progress=None,
                      model_kwargs=None):
    """Run the reversibility test; write ``reversibility.json`` and a figure.

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
        Seeds the start/goal draws and the mixtures.
    repeats : ignored
    shape : str, default="Sshape"
        LASA shape of the base demonstration.
    n_pairs : int, default=8
        Number of (start, goal) pairs, i.e. demonstrations in S1.
    region : float, default=0.15
        Radius of the start and goal discs, as a fraction of the base extent.
    n_components, n_points, plot, progress, model_kwargs : see ``run_letters``.

    Returns
    -------
    dict
    """
    from pndmp_core.pndmp import PNDMP

    started, out_dir = start_run(out_dir)
    t_base, base = load_lasa(shape, n_demos=1, step=5)[0]
    base = np.column_stack([np.interp(np.linspace(0, t_base[-1], n_points), t_base, base[:, d])
                            for d in range(base.shape[1])])
    duration = float(t_base[-1])
    extent = float(np.max(np.ptp(base, axis=0)))
    rng = np.random.default_rng(model_seed(seed, 11))
    starts = _disc(rng, n_pairs, base[0], region * extent)
    goals = _disc(rng, n_pairs, base[-1], region * extent)
    s1 = affine_copies(base, starts, goals)
    times = np.linspace(0.0, duration, n_points)
    results, s2_all = {}, {}
    kwargs = dict(n_path_steps=1, path_tol=1e-6)
    kwargs.update(model_kwargs or {})
    with Progress(progress, len(SETTINGS), "reversibility") as bar:
        for label, scaling in SETTINGS:
            model = PNDMP(n_components, amplitude_scaling=scaling, n_points=n_points,
                          random_state=model_seed(seed, 12), **kwargs)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                model.fit([(times, y) for y in s1])
            s2 = np.array([shape_of(model.generate(a, b, duration=duration, n_points=n_points))
                           for a, b in zip(starts, goals)])
            err = np.array([rmse(b, a) for a, b in zip(s1, s2)]) / extent
            results[label] = dict(amplitude_scaling=scaling, error_mean=float(err.mean()),
                                  error_max=float(err.max()), errors=err.tolist(),
                                  scaled_dims=np.asarray(model.scaled_dims_).tolist())
            s2_all[label] = s2
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                alone = PNDMP(n_components, amplitude_scaling=scaling, n_points=n_points,
                              random_state=model_seed(seed, 12), **kwargs).fit([(times, base)])
            own = shape_of(alone.generate(base[0], base[-1], duration=duration,
                                          n_points=n_points))
            results[label]["floor"] = rmse(own, base) / extent
            bar.update()
    figures = _plot(out_dir, s1, s2_all) if plot else []
    rows = [[label, r["error_mean"], r["error_max"], r["floor"]]
            for label, r in results.items()]
    result = dict(seed=seed, shape=shape, n_pairs=n_pairs, region=region, extent=extent,
                  n_components=n_components, starts=starts, goals=goals, settings=results,
                  table=dict(columns=["method", "error/extent (mean)", "error/extent (max)",
                                      "floor (base alone)"], rows=rows),
                  figures=figures)
    return write_result(out_dir, "reversibility", result, started)


def _plot(out_dir, s1, s2_all):
    plt = pyplot()
    if plt is None:
        return []
    fig, axes = plt.subplots(1, len(s2_all), figsize=(4.2 * len(s2_all), 3.8), squeeze=False)
    for ax, (label, s2) in zip(axes[0], s2_all.items()):
        for a, b in zip(s1, s2):
            ax.plot(a[:, 0], a[:, 1], color="0.6", lw=1.0)
            ax.plot(b[:, 0], b[:, 1], color="tab:blue", lw=1.0, ls="--")
        ax.set_title(f"{label}\ngrey S1, blue dashed S2")
        ax.set_aspect("equal")
    return [save_figure(fig, out_dir, "reversibility.png")]
