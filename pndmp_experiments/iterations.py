"""Iterations experiment (docs/method.md, 8.1): EM vs PNEM and Kmeans vs PNKmeans on the letters.

The paper reports that the PN variants need fewer iterations. Here, per letter, the force
samples ``U`` (10 positives) and ``V`` (2 seeded negatives, as in the letters experiment) are
built once; then for every repeat, with the same seed for both:

- EM: ``PNGaussianMixture(K, negative_weight=0)`` on ``U``, initialised by plain k-means;
- PNEM: ``PNGaussianMixture(K, negative_weight=lambda)`` on ``U`` and ``V``, initialised by
  PNKmeans (same k-means++ centres, since both draw them from ``U`` with the same seed);

with the same tolerance and ``max_iter``. Reported: the mean accepted iterations of EM and
PNEM (over all runs, and over the runs that converged), how many PNEM runs stalled (a cap made
the M-step a descent direction; method 4.7) or hit ``max_iter``, and the mean iterations of the
two initialisations with the number of PNKmeans cycles. Whichever way it comes out.
"""
from __future__ import annotations

import logging
import time
import warnings

import numpy as np

from ._common import (chunks, EXPERIMENT_MODEL, model_seed, parallel_map, Progress, start_run,
                      summary, write_result)
from .letters import LETTERS, letter_task

__all__ = ["run_iterations"]

logger = logging.getLogger(__name__)


def _force_samples(task, n_points):
    from pndmp_core.pndmp import PNDMP

    kw = dict(EXPERIMENT_MODEL)
    model = PNDMP(1, negative_weight=0.5, n_points=n_points, random_state=0, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(task["positives"], task["negatives"])
    return np.vstack(model.positive_samples_), np.vstack(model.negative_samples_)


def _repeats(letter, first, stop, seed, data_dir, n_points, n_components, negative_weight,
             kw):
    """Repeats ``first..stop-1`` of one letter (a worker: top-level, picklable arguments)."""
    from pndmp_core.mixture import PNGaussianMixture

    task = letter_task(letter, seed=seed, data_dir=data_dir)
    U, V = _force_samples(task, n_points)
    rec = {k: [] for k in ("em_n_iter", "em_converged", "pnem_n_iter", "pnem_converged",
                           "pnem_stalled", "km_n_iter", "pnkm_n_iter", "pnkm_cycled",
                           "pnem_backtracks", "em_time_s", "pnem_time_s")}
    for r in range(first, stop):
        rs = model_seed(seed, ord(letter[0]), r)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            em = PNGaussianMixture(n_components, negative_weight=0.0, random_state=rs,
                                   **kw).fit(U)
            t1 = time.perf_counter()
            pn = PNGaussianMixture(n_components, negative_weight=negative_weight,
                                   random_state=rs, **kw).fit(U, V)
            t2 = time.perf_counter()
        rec["em_n_iter"].append(int(em.n_iter_))
        rec["em_converged"].append(bool(em.converged_))
        rec["pnem_n_iter"].append(int(pn.n_iter_))
        rec["pnem_converged"].append(bool(pn.converged_))
        rec["pnem_stalled"].append(bool(pn.stalled_))
        rec["pnem_backtracks"].append(int(pn.n_backtracks_))
        rec["km_n_iter"].append(int(em.init_n_iter_))
        rec["pnkm_n_iter"].append(int(pn.init_n_iter_))
        rec["pnkm_cycled"].append(bool(pn.init_cycled_))
        rec["em_time_s"].append(t1 - t0)
        rec["pnem_time_s"].append(t2 - t1)
    return rec


def run_iterations(out_dir, seed=0, repeats=50, *, letters=LETTERS, negative_weight=0.5,
                   n_components=10, tol=1e-6, max_iter=200, n_points=200, data_dir=None,
                   plot=True, progress=None, mixture_kwargs=None, n_jobs=1):
    """Run the iterations experiment; write ``iterations.json`` (and a bar chart).

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
    repeats : int, default=50
        Initialisation seeds per letter (50, not the letters' 100, to keep ``all`` within
        its time budget: each repeat is two full fits, EM and PNEM with its own internal EM
        reference).
    letters : sequence of str, default=("B", "E", "Q", "T", "X")
    negative_weight : float, default=0.5
    n_components : int, default=10
    tol : float, default=1e-6
        Same for EM and PNEM (absolute, on the per-sample objective).
    max_iter : int, default=200
    n_points : int, default=200
    data_dir : path-like, optional
    plot : bool, default=True
    progress : callable, optional
    mixture_kwargs : dict, optional
        Extra ``PNGaussianMixture`` settings for both.
    n_jobs : int, default=1
        Worker processes (results do not depend on it).

    Returns
    -------
    dict
    """
    started, out_dir = start_run(out_dir)
    kw = {"init": "pnkmeans", "tol": tol, "max_iter": max_iter, **(mixture_kwargs or {})}
    per_letter, rows = {}, []
    totals = {k: [] for k in ("em", "pnem", "km", "pnkm")}
    totals_flags = dict(stalled=0, pnem_max_iter=0, em_max_iter=0, cycles=0, runs=0)
    jobs = [(letter, a, b, seed, data_dir, n_points, n_components, negative_weight, kw)
            for letter in letters for a, b in chunks(repeats, max(1, 2 * int(n_jobs or 1)))]
    with Progress(progress, len(letters) * repeats, "iterations") as bar:
        results = parallel_map(_repeats, jobs, n_jobs, bar, weight=lambda job: job[2] - job[1])
    for letter in letters:
        rec = {}
        for job, res in zip(jobs, results):
            if job[0] == letter:
                for key, values in res.items():
                    rec.setdefault(key, []).extend(values)
        em_it = np.array(rec["em_n_iter"])
        pn_it = np.array(rec["pnem_n_iter"])
        em_conv = np.array(rec["em_converged"])
        pn_conv = np.array(rec["pnem_converged"])
        stalled = int(np.sum(rec["pnem_stalled"]))
        cycles = int(np.sum(rec["pnkm_cycled"]))
        pn_maxed = int(np.sum(~pn_conv & ~np.array(rec["pnem_stalled"])))
        per_letter[letter] = dict(
            em=summary(em_it), pnem=summary(pn_it),
            em_converged_only=summary(em_it[em_conv]),
            pnem_converged_only=summary(pn_it[pn_conv]),
            em_converged=int(em_conv.sum()), pnem_converged=int(pn_conv.sum()),
            pnem_stalled=stalled, pnem_max_iter=pn_maxed,
            em_max_iter=int((~em_conv).sum()),
            kmeans=summary(rec["km_n_iter"]), pnkmeans=summary(rec["pnkm_n_iter"]),
            pnkmeans_cycles=cycles, pnem_backtracks=summary(rec["pnem_backtracks"]),
            em_time_s=summary(rec["em_time_s"]), pnem_time_s=summary(rec["pnem_time_s"]),
            raw=rec)
        totals["em"] += rec["em_n_iter"]
        totals["pnem"] += rec["pnem_n_iter"]
        totals["km"] += rec["km_n_iter"]
        totals["pnkm"] += rec["pnkm_n_iter"]
        totals_flags["stalled"] += stalled
        totals_flags["pnem_max_iter"] += pn_maxed
        totals_flags["em_max_iter"] += int((~em_conv).sum())
        totals_flags["cycles"] += cycles
        totals_flags["runs"] += repeats
        rows.append([letter, float(em_it.mean()), float(pn_it.mean()), stalled, pn_maxed,
                     int((~em_conv).sum()), float(np.mean(rec["km_n_iter"])),
                     float(np.mean(rec["pnkm_n_iter"])), cycles])
    rows.append(["all", float(np.mean(totals["em"])), float(np.mean(totals["pnem"])),
                 totals_flags["stalled"], totals_flags["pnem_max_iter"],
                 totals_flags["em_max_iter"], float(np.mean(totals["km"])),
                 float(np.mean(totals["pnkm"])), totals_flags["cycles"]])
    columns = ["letter", "EM iter", "PNEM iter", "PNEM stalled", "PNEM max_iter",
               "EM max_iter", "Kmeans iter", "PNKmeans iter", "PNKmeans cycles"]
    figures = _plot(out_dir, rows[:-1]) if plot else []
    notes = []
    for letter, per in per_letter.items():
        notes.append(
            f"{letter}: over converged runs only, EM {per['em_converged_only']['mean']:.1f} "
            f"iterations ({per['em_converged']}/{repeats} converged), PNEM "
            f"{per['pnem_converged_only']['mean']:.1f} ({per['pnem_converged']}/{repeats} "
            "converged; the others stalled)")
    result = dict(seed=seed, repeats=repeats, letters=list(letters),
                  negative_weight=negative_weight, n_components=n_components, tol=tol,
                  max_iter=max_iter, per_letter=per_letter, totals=totals_flags,
                  table=dict(columns=columns, rows=rows), notes=notes, figures=figures)
    return write_result(out_dir, "iterations", result, started)


def _plot(out_dir, rows):
    from ._common import pyplot, save_figure

    plt = pyplot()
    if plt is None:
        return []
    letters = [r[0] for r in rows]
    x = np.arange(len(rows))
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    for ax, (a, b, title) in zip(axes, ((1, 2, "EM vs PNEM"), (6, 7, "Kmeans vs PNKmeans"))):
        ax.bar(x - 0.2, [r[a] for r in rows], 0.4, label=title.split(" vs ")[0])
        ax.bar(x + 0.2, [r[b] for r in rows], 0.4, label=title.split(" vs ")[1])
        ax.set_xticks(x, letters)
        ax.set_ylabel("mean iterations")
        ax.set_title(title)
        ax.legend(fontsize=8)
    return [save_figure(fig, out_dir, "iterations.png")]
