"""End-to-end demonstrations that need no simulator: ``pndmp demo letters``.

:func:`letters_demo` learns one letter of the 2D letters set from its first 10
demonstrations and two reproducible negatives (a positive with a smooth local deformation,
:func:`pndmp_core.datasets.make_letter_negatives`), then recovers the letter for three values
of the negative weight through the lambda path, and reports how far each recovered letter is
from the negatives (RMSE over each negative's deformed segment, where the failure is) and
from the nearest positive; the task and the distances are those of ``pndmp experiment
letters`` (:mod:`pndmp_experiments.letters`).
"""
from __future__ import annotations

import json
import logging
import time
import warnings
from pathlib import Path

import numpy as np

from .letters import letter_task, trajectory_distances
from pndmp_core.pndmp import PNDMP

__all__ = ["letters_demo"]

logger = logging.getLogger(__name__)


def letters_demo(out_dir, *, seed=0, letter="B", n_components=12, negative_weight=0.5,
                 query_weights=(0.0, 0.5, 1.0), data_dir=None, plot=True):
    """Learn a letter with two negatives and recover it for several negative weights.

    Parameters
    ----------
    out_dir : path-like
        Folder for ``letters_demo.json`` and ``letters_demo.png`` (created if missing).
    seed : int, default=0
        Seed of the negatives and of the k-means++ initialisation.
    letter : str, default="B"
    n_components : int, default=12
    negative_weight : float, default=0.5
        lambda used for training (top of the lambda path).
    query_weights : sequence of float, default=(0.0, 0.5, 1.0)
        lambda values recovered at request time (above ``negative_weight`` by extrapolation).
    data_dir : path-like, optional
        Folder of the letters (see :func:`pndmp_core.datasets.letters_dir`).
    plot : bool, default=True
        Write the PNG (needs matplotlib).

    Returns
    -------
    dict
        Per queried lambda: distance to the negatives, RMSE to the nearest positive, goal
        error; plus the fit's iterations and timings. Also written as JSON.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    task = letter_task(letter, seed=seed, data_dir=data_dir)
    positives = [y for _, y in task["positives"]]
    negatives = [y for _, y in task["negatives"]]
    model = PNDMP(n_components=n_components, negative_weight=negative_weight,
                  random_state=seed)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model.fit(task["positives"], task["negatives"])
    fit_seconds = time.perf_counter() - t0
    rows = []
    trajectories = {}
    for lam in query_weights:
        t1 = time.perf_counter()
        traj = model.generate(task["start"], task["goal"], negative_weight=float(lam))
        gen_ms = 1e3 * (time.perf_counter() - t1)
        nominal = traj.position[:traj.end_index + 1]      # without the settling tail
        trajectories[lam] = nominal
        dist = trajectory_distances(nominal, task)
        rows.append({
            "negative_weight": float(lam),
            "distance_to_negatives": dist["neg_segment"],
            "rmse_to_nearest_positive": dist["pos_nearest"],
            "goal_error": traj.goal_error,
            "generate_ms": gen_ms,
        })
    results = {
        "letter": letter,
        "seed": seed,
        "n_positives": len(positives),
        "negatives": [s.__dict__ for s in task["specs"]],
        "n_components": n_components,
        "trained_negative_weight": negative_weight,
        "path_negative_weights": model.path_.negative_weights.tolist(),
        "fit_seconds": fit_seconds,
        "fit_iterations": [int(f.n_iter_) for f in model.fits_],
        "fit_stalled": [bool(f.stalled_) for f in model.fits_],
        "warnings": sorted({str(w.message) for w in caught}),
        "rows": rows,
    }
    (out / "letters_demo.json").write_text(json.dumps(results, indent=2))
    if plot:
        _plot(out / "letters_demo.png", letter, positives, negatives, trajectories)
        results["figure"] = str(out / "letters_demo.png")
    return results


def _plot(path, letter, positives, negatives, trajectories):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6))
    for i, p in enumerate(positives):
        ax.plot(p[:, 0], p[:, 1], color="0.7", lw=1, label="positives" if i == 0 else None)
    for i, n in enumerate(negatives):
        ax.plot(n[:, 0], n[:, 1], color="tab:red", lw=1.5, ls="--",
                label="negatives" if i == 0 else None)
    colors = plt.cm.viridis(np.linspace(0, 0.85, len(trajectories)))
    for c, (lam, y) in zip(colors, trajectories.items()):
        ax.plot(y[:, 0], y[:, 1], color=c, lw=2.2, label=f"recovered, lambda = {lam:g}")
    ax.set_aspect("equal")
    ax.set_title(f"Letter {letter}: PNDMP with two negative demonstrations")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
