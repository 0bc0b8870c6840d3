"""Grasping in the grid box over every cell pair (method 8.5): lambda = 0, PNDMP-DAgger, physics.

All 72 ordered (bottle cell, target cell) pairs of the 3 x 3 box in PyBullet, with the grasp
demo's expert demonstrations and models (8 expert transfers between random cells and 6
approaches; PNDMP at lambda = 0.6 and at lambda = 0, fitted once per seed). The bottle stands
at the front of its cell, facing the target, with the seed's jitter and yaw; its true pose is
used (no camera). Per pair: whether the lambda = 0 transfer plan collides (executed once,
kinematically, with the demo's 3 mm safety margin); whether PNDMP-DAgger clears the transfer
within 6 iterations, its iterations and its shape (RMSE to the nearest positive demonstration,
in the transfer frame); when it clears, DAgger on the approach and the physics replay of both
plans (the bottle ends upright in the target cell; placement error: its final (x, y) against
the planned place point).

Rates over the pairs run: lambda = 0 collision rate, DAgger success rate (also among the pairs
whose lambda = 0 plan collides), physics success rate (bottle upright in the target cell; a pair
that does not clear counts as a failure). The figure is the 9 x 9 from-cell x to-cell grid
coloured by outcome, beside the lambda = 0 plan's minimum clearance.
"""
from __future__ import annotations

import logging
import sys
import warnings

import numpy as np

from pndmp_sim_bridge.demos.grasp import fit_grasp_models
from pndmp_sim_bridge.demos.grasp_pair import OUTCOMES, run_grasp_pair

from ._common import parallel_map, Progress, pyplot, save_figure, start_run, summary, write_result

__all__ = ["ALL_PAIRS", "parse_pairs", "run_grasp_grid"]

logger = logging.getLogger(__name__)

ALL_PAIRS = tuple((a, b) for a in range(9) for b in range(9) if a != b)
"""The 72 ordered (from, to) pairs, row-major."""

_COLOURS = {"clear": "#a6dba0", "cleared": "#1b7837", "physics_failed": "#f1a340",
            "dagger_failed": "#d7191c"}
_LABELS = {"clear": "lambda=0 clears, placed", "cleared": "lambda=0 collides, DAgger cleared, "
           "placed", "physics_failed": "DAgger cleared, approach or replay failed",
           "dagger_failed": "DAgger did not clear"}


def parse_pairs(text):
    """Pairs from ``"all"`` or ``"A-B,C-D,..."`` (cells 0..8): a list of (int, int)."""
    if text.strip() == "all":
        return list(ALL_PAIRS)
    pairs = []
    for item in text.split(","):
        parts = item.strip().split("-")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"pairs must be 'all' or 'A-B,C-D,...', got {text!r}.")
        pairs.append((int(parts[0]), int(parts[1])))
    return _check_pairs(pairs)


def _check_pairs(pairs):
    out = []
    for pair in pairs:
        a, b = (int(v) for v in pair)
        if (a, b) not in ALL_PAIRS:
            raise ValueError(f"pairs must be distinct cells in 0..8, got {tuple(pair)}.")
        if (a, b) in out:
            raise ValueError(f"pairs must not repeat, got {(a, b)} twice.")
        out.append((a, b))
    if not out:
        raise ValueError("pairs must not be empty, got [].")
    return out


def _pair_job(a, b, models, models0, seed, max_iter, physics, stream):
    """One pair in a worker: its own PyBullet clients (scenes are built per pair)."""
    if isinstance(stream, str):
        stream = getattr(sys, stream)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_grasp_pair(a, b, models, models0, seed=seed, max_iter=max_iter,
                              physics=physics, progress_stream=stream)


def _rate(k, n):
    return f"{k}/{n} ({100.0 * k / n:.1f} %)" if n else "n/a"


def _mm(values):
    s = summary(1e3 * np.asarray(values, float))
    return s["mean"] if s["n"] else None


def _pair_line(k, n, r):
    a, b = r["pair"]
    l0, d = r["lambda0"], r["dagger"]
    phys = r["physics"]
    if phys is not None:
        ph = (f"placed, error {1e3 * phys['placement_error']:.1f} mm" if phys["success"]
              else f"failed (final cell {phys['final_cell']})")
    elif r["approach"] is not None:
        ph = f"approach {r['approach']['status']}"
    else:
        ph = "not run"
    return (f"[grasp-grid] {k}/{n} pair {a} -> {b}: lambda=0 "
            f"{'collides' if l0['collides'] else 'clears'} "
            f"(min clearance {1e3 * l0['min_clearance']:.2f} mm); DAgger {d['status']} after "
            f"{d['n_iter']} it., shape rmse {1e3 * d['shape_rmse']:.1f} mm; physics: {ph}; "
            f"{r['wall_time']:.1f} s")


def _group_column(rows, physics):
    n = len(rows)
    ok = [r for r in rows if r["dagger"]["success"]]
    placed = [r for r in rows if r["physics"] is not None and r["physics"]["success"]]
    col = [n, _rate(len(ok), n),
           summary([r["dagger"]["n_iter"] for r in ok])["mean"],
           _mm([r["dagger"]["shape_rmse"] for r in ok]),
           _mm([r["lambda0"]["shape_rmse"] for r in rows])]
    col += [_rate(len(placed), n) if physics else None,
            _mm([r["physics"]["placement_error"] for r in placed]) if physics else None]
    return col


def run_grasp_grid(out_dir, seed=0, repeats=None, *, pairs=None, max_iter=6, physics=True,
                   negative_weight=0.6, n_demos=8, n_jobs=2, plot=True, progress=None,
                   progress_stream=None):
    """Run the grid-box grasp for every (or the given) cell pair; write ``grasp-grid.json``.

    Parameters
    ----------
    out_dir : path-like
    seed : int, default=0
        Seeds the demonstrations, the models and the tasks' jitter and yaw.
    repeats : ignored
    pairs : sequence of (int, int), optional
        Ordered (from, to) cell pairs; None: all 72 (:data:`ALL_PAIRS`).
    max_iter : int, default=6
        Maximum DAgger iterations per phase.
    physics : bool, default=True
        Replay the pairs that clear with physics (about half the run time).
    negative_weight : float, default=0.6
        lambda of PNDMP.
    n_demos : int, default=8
        Expert transfer demonstrations.
    n_jobs : int, default=2
        Worker processes (each builds its own PyBullet clients).
    plot : bool, default=True
    progress : callable, optional
        A progress-bar factory (see ``Progress``).
    progress_stream : file-like, optional
        One line per pair (as it completes) and, from workers when it is ``sys.stderr`` or
        ``sys.stdout`` (or in this process with ``n_jobs=1``), one per DAgger iteration.

    Returns
    -------
    dict
        ``pairs`` (per pair: see :func:`pndmp_sim_bridge.demos.grasp_pair.run_grasp_pair`),
        ``rates``, ``summary``, ``matrix`` (9 x 9 outcome per (from, to), None where not
        run), ``table``, ``figures``.
    """
    started, out_dir = start_run(out_dir)
    pairs = list(ALL_PAIRS) if pairs is None else _check_pairs(pairs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        models = fit_grasp_models(negative_weight, n_demos, seed)
        models0 = fit_grasp_models(0.0, n_demos, seed)
    in_process = n_jobs is None or n_jobs <= 1 or len(pairs) <= 1
    if in_process:
        stream = progress_stream
    else:
        stream = next((name for name in ("stderr", "stdout")
                       if progress_stream is getattr(sys, name)), None)
    jobs = [(a, b, models, models0, seed, max_iter, physics, stream) for a, b in pairs]
    done = []

    def report(job, result):
        done.append(result)
        if progress_stream is not None:
            print(_pair_line(len(done), len(jobs), result), file=progress_stream, flush=True)

    with Progress(progress, len(jobs), "grasp-grid") as bar:
        results = parallel_map(_pair_job, jobs, n_jobs=n_jobs, bar=bar, on_result=report)
    result = _summarise(results, pairs, physics)
    result.update(seed=seed, max_iter=max_iter, physics=physics,
                  negative_weight=negative_weight, n_demos=n_demos,
                  demonstrations={"transfer_pairs": models["pairs"],
                                  "approach_cells": models["cells"]})
    result["figures"] = _plot(out_dir, result) if plot else []
    return write_result(out_dir, "grasp-grid", result, started)


def _summarise(results, pairs, physics):
    n = len(results)
    col = [r for r in results if r["lambda0"]["collides"]]
    clear = [r for r in results if not r["lambda0"]["collides"]]
    ok = [r for r in results if r["dagger"]["success"]]
    placed = [r for r in results if r["physics"] is not None and r["physics"]["success"]]
    rates = {"lambda0_collision": len(col) / n,
             "dagger_success": len(ok) / n,
             "dagger_success_lambda0_collides": len([r for r in col if r["dagger"]["success"]])
             / len(col) if col else None,
             "physics_success": len(placed) / n if physics else None,
             "physics_success_of_dagger_success": len(placed) / len(ok)
             if physics and ok else None}
    counts = {o: sum(r["outcome"] == o for r in results) for o in OUTCOMES}
    stats = {
        "n_pairs": n, "n_lambda0_collides": len(col), "n_dagger_success": len(ok),
        "n_physics_success": len(placed) if physics else None, "outcomes": counts,
        "dagger_iterations": summary([r["dagger"]["n_iter"] for r in ok]),
        "dagger_iterations_lambda0_collides": summary(
            [r["dagger"]["n_iter"] for r in col if r["dagger"]["success"]]),
        "shape_rmse": summary([r["dagger"]["shape_rmse"] for r in ok]),
        "shape_rmse_lambda0": summary([r["lambda0"]["shape_rmse"] for r in results]),
        "shape_rmse_ratio_lambda0_collides": summary(
            [r["dagger"]["shape_rmse"] / r["lambda0"]["shape_rmse"] for r in col
             if r["dagger"]["success"]]),
        "lambda0_min_clearance": summary([r["lambda0"]["min_clearance"] for r in results]),
        "placement_error": summary([r["physics"]["placement_error"] for r in placed]),
        "wall_time_per_pair": summary([r["wall_time"] for r in results]),
        "failed_pairs": [r["pair"] for r in results if r["outcome"] in
                         ("dagger_failed", "physics_failed")],
    }
    matrix = [[None] * 9 for _ in range(9)]
    for r in results:
        a, b = r["pair"]
        matrix[a][b] = r["outcome"]
    rows = [["pairs"], ["lambda=0 collides"], ["DAgger success (<= max_iter)"],
            ["DAgger iterations (mean, successes)"], ["shape RMSE final (mm, successes)"],
            ["shape RMSE lambda=0 (mm)"], ["physics: upright in target cell"],
            ["placement error (mm, mean)"]]
    groups = [results, col, clear]
    cols = [_group_column(g, physics) for g in groups]
    for i, row in enumerate(rows):
        if i == 1:
            row += [_rate(len(col), n), None, None]
            continue
        k = i if i == 0 else i - 1
        row += [c[k] for c in cols]
    table = dict(columns=["", "all pairs", "lambda=0 collides", "lambda=0 clears"], rows=rows)
    notes = [f"lambda = 0 collision rate {_rate(len(col), n)}; DAgger success rate "
             f"{_rate(len(ok), n)} (of the colliding pairs "
             f"{_rate(len([r for r in col if r['dagger']['success']]), len(col))})"
             + (f"; physics success rate {_rate(len(placed), n)}" if physics else ""),
             "outcomes: " + ", ".join(f"{o} {c}" for o, c in counts.items())]
    if stats["failed_pairs"]:
        notes.append("failed pairs (from, to): " + ", ".join(
            f"{a}->{b}" for a, b in stats["failed_pairs"]))
    return dict(pairs=results, rates=rates, summary=stats, matrix=matrix, table=table,
                notes=notes)


def _plot(out_dir, result):
    plt = pyplot()
    if plt is None:
        return []
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    codes = {o: i for i, o in enumerate(OUTCOMES)}
    grid = np.full((9, 9), np.nan)
    clearance = np.full((9, 9), np.nan)
    iters = {}
    for r in result["pairs"]:
        a, b = r["pair"]
        grid[a, b] = codes[r["outcome"]]
        clearance[a, b] = 1e3 * r["lambda0"]["min_clearance"]
        iters[(a, b)] = r["dagger"]["n_iter"]
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12.5, 5.4))
    cmap = ListedColormap([_COLOURS[o] for o in OUTCOMES]).with_extremes(bad="white")
    ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=-0.5, vmax=len(OUTCOMES) - 0.5)
    for (a, b), k in iters.items():
        ax.text(b, a, str(k), ha="center", va="center", fontsize=8)
    for c in range(9):
        ax.add_patch(plt.Rectangle((c - 0.5, c - 0.5), 1, 1, color="0.6"))
    ax.set_title("outcome per pair (number: DAgger iterations)", fontsize=10)
    ax.legend(handles=[Patch(color=_COLOURS[o], label=_LABELS[o]) for o in OUTCOMES],
              fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    margin = 1e3 * result["pairs"][0]["safety_margin"]
    span = max(np.nanmax(np.abs(clearance - margin)), 1e-3)
    im = ax2.imshow(np.ma.masked_invalid(clearance), cmap="RdBu", vmin=margin - span,
                    vmax=margin + span)
    for c in range(9):
        ax2.add_patch(plt.Rectangle((c - 0.5, c - 0.5), 1, 1, color="0.6"))
    fig.colorbar(im, ax=ax2, label=f"lambda=0 min clearance (mm; safety margin {margin:.0f})")
    ax2.set_title("lambda = 0 plan: minimum clearance", fontsize=10)
    for a_ in (ax, ax2):
        a_.set_xticks(range(9))
        a_.set_yticks(range(9))
        a_.set_xlabel("to cell")
        a_.set_ylabel("from cell")
    fig.tight_layout()
    return [save_figure(fig, out_dir, "grasp_grid.png")]
