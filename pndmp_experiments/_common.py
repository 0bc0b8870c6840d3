"""Helpers shared by the experiments: output files, metrics, seeds, progress, plotting.

matplotlib is an optional extra (``plot``): it is imported only inside :func:`pyplot`, with
the Agg backend, so that the experiments run (without figures) where it is absent.
"""
from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from pndmp_core.model_io import to_jsonable
from pndmp_core.demonstration import demo_positions as shape_of  # a Trajectory's part up to x = 1
from pndmp_core.demonstration import resample_path as resample

__all__ = [
    "EXPERIMENT_MODEL",
    "chunks",
    "parallel_map",
    "Progress",
    "jerk_cost",
    "model_seed",
    "paired_tests",
    "pyplot",
    "resample",
    "rmse",
    "save_figure",
    "shape_of",
    "summary",
    "write_result",
]

logger = logging.getLogger(__name__)

EXPERIMENT_MODEL = dict(n_path_steps=1, path_tol=1e-6)
"""PNDMP settings every experiment uses unless it says otherwise: one PNEM fit on the lambda
path (lambda = 0, then the training lambda, warm-started) at the usual tolerance 1e-6: the
library default (4 steps at 1e-8) is several times slower per fit, and the letters experiment
makes 500 fits."""


class Progress:
    """A progress sink: ``factory(total=..., desc=...)`` objects with ``update``/``close``.

    The experiments call ``Progress(factory, total, desc)``; the CLI passes a tqdm factory,
    tests and library users pass nothing (no output).
    """

    def __init__(self, factory, total, desc):
        self._bar = factory(total=total, desc=desc) if factory is not None else None

    def update(self, n=1):
        if self._bar is not None:
            self._bar.update(n)

    def write(self, message):
        """Print one line on stderr above the bar (``bar.write``); nothing without a bar."""
        if self._bar is None:
            return
        write = getattr(self._bar, "write", None)
        if write is not None:
            write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr, flush=True)

    def close(self):
        if self._bar is not None:
            self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def model_seed(*keys):
    """A reproducible 32-bit seed from integer keys (``SeedSequence`` entropy mixing)."""
    return int(np.random.SeedSequence([int(k) for k in keys]).generate_state(1)[0])


def rmse(a, b, mask=None):
    """Root mean squared Euclidean distance of two paths (resampled to ``a``'s length)."""
    a = np.asarray(a, dtype=float)
    b = resample(b, a.shape[0])
    sq = np.sum((a - b) ** 2, axis=1)
    if mask is not None:
        sq = sq[mask]
    return float(np.sqrt(np.mean(sq)))


def jerk_cost(t, position):
    """Mean squared jerk ``(1/T) int ||y'''||^2 dt`` by finite differences (units^2 / s^6)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(position, dtype=float)
    jerk = y
    for _ in range(3):
        jerk = np.gradient(jerk, t, axis=0)
    sq = np.sum(jerk ** 2, axis=1)
    return float(np.sum(0.5 * (sq[1:] + sq[:-1]) * np.diff(t)) / (t[-1] - t[0]))


def summary(values):
    """Mean, standard deviation (ddof=1), min, max and count of finite values."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return dict(mean=float("nan"), std=float("nan"), min=float("nan"),
                    max=float("nan"), n=0)
    return dict(mean=float(v.mean()), std=float(v.std(ddof=1)) if v.size > 1 else 0.0,
                min=float(v.min()), max=float(v.max()), n=int(v.size))


def start_run(out_dir):
    """Start an experiment: ``(started, out_dir)``, the clock (perf_counter s) and the folder.

    The folder (a Path) is created if missing; ``started`` goes to :func:`write_result`.
    """
    started = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return started, out_dir


def write_result(out_dir, name, result, started):
    """Add ``name`` and ``elapsed_s`` to ``result``, write ``<name>.json``; return it."""
    result = dict(result)
    result["name"] = name
    result["elapsed_s"] = time.perf_counter() - started
    result = to_jsonable(result)
    path = Path(out_dir) / f"{name}.json"
    path.write_text(json.dumps(result, indent=2, sort_keys=False) + "\n")
    logger.info("wrote %s", path)
    return result


def pyplot():
    """matplotlib.pyplot with the Agg backend, or None when matplotlib is not installed."""
    try:
        import matplotlib
    except ImportError:
        logger.warning("matplotlib is not installed (pip install 'pndmp[plot]'): no figures")
        return None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out_dir, filename):
    """Save and close ``fig`` as ``out_dir/filename``; return the file name."""
    plt = pyplot()
    fig.savefig(Path(out_dir) / filename, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return filename


def paired_tests(before, after):
    """Paired t-test and Wilcoxon signed-rank test of ``after - before``.

    ``t_pvalue`` and ``wilcoxon_pvalue`` are two-sided; ``wilcoxon_greater_pvalue`` tests the
    one-sided alternative that ``after`` is larger.
    """
    from scipy import stats

    before = np.asarray(before, dtype=float)
    after = np.asarray(after, dtype=float)
    diff = after - before
    out = dict(mean_difference=float(diff.mean()) if diff.size else float("nan"),
               fraction_increased=float(np.mean(diff > 0)) if diff.size else float("nan"),
               t_statistic=float("nan"), t_pvalue=float("nan"),
               wilcoxon_statistic=float("nan"), wilcoxon_pvalue=float("nan"),
               wilcoxon_greater_pvalue=float("nan"))
    if diff.size >= 2 and np.any(diff != diff[0]):
        t = stats.ttest_rel(after, before)
        out.update(t_statistic=float(t.statistic), t_pvalue=float(t.pvalue))
    if diff.size >= 2 and np.any(diff != 0):
        w = stats.wilcoxon(after, before)
        g = stats.wilcoxon(after, before, alternative="greater")
        out.update(wilcoxon_statistic=float(w.statistic), wilcoxon_pvalue=float(w.pvalue),
                   wilcoxon_greater_pvalue=float(g.pvalue))
    return out


def chunks(n, n_chunks):
    """Split ``range(n)`` into at most ``n_chunks`` contiguous ``(start, stop)`` pairs."""
    n_chunks = max(1, min(int(n_chunks), int(n)))
    edges = np.linspace(0, n, n_chunks + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def parallel_map(fn, jobs, n_jobs=1, bar=None, weight=None, on_result=None):
    """``[fn(*job) for job in jobs]``, in order, over ``n_jobs`` processes.

    ``bar.update(weight(job))`` and ``on_result(job, result)`` are called in this process as
    each job completes. ``n_jobs=1`` runs in this process (no pickling, easier debugging).
    """
    weight = weight or (lambda job: 1)
    jobs = list(jobs)
    if n_jobs is None or n_jobs <= 1 or len(jobs) <= 1:
        out = []
        for job in jobs:
            out.append(fn(*job))
            if bar is not None:
                bar.update(weight(job))
            if on_result is not None:
                on_result(job, out[-1])
        return out
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results = [None] * len(jobs)
    with ProcessPoolExecutor(max_workers=int(n_jobs)) as pool:
        futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if bar is not None:
                bar.update(weight(jobs[i]))
            if on_result is not None:
                on_result(jobs[i], results[i])
    return results
