"""Core benchmarks: one table, every row measured beside its reference in the same run.

Run:  .venv/bin/python bench/core.py  [--quick]

Rows are produced by the functions in ``ROWS``; each returns a list of ``Row``. To add a row
(e.g. the DMP ``generate`` row), write a function returning rows and put it in ``ROWS`` (the
placeholder :func:`rows_generate` marks the place). Timings are the median of ``repeats``
runs after one warm-up run; the ratio is ours / reference (below 1 = we are faster).

BLAS note (see the workplace's env README): on some processors OPENBLAS_CORETYPE and
OPENBLAS_L2_SIZE are set to work around old OpenBLAS bugs; they slow a current numpy. To
benchmark without them, unset both in the benchmark command only and check the kernel that
threadpoolctl reports (printed in the header). Never change them in tests or CI.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import warnings
from dataclasses import dataclass

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pndmp_core.gmr import gmr_condition, gmr_predict  # noqa: E402
from pndmp_core.mixture import ConvergenceWarning, PNGaussianMixture  # noqa: E402


@dataclass
class Row:
    name: str
    ours: float          # seconds
    reference: float     # seconds
    reference_name: str
    note: str = ""

    @property
    def ratio(self):
        return self.ours / self.reference if self.reference > 0 else float("nan")


def _median_time(fn, repeats):
    fn()                                    # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


# --------------------------------------------------------------------------- mixtures
def _mixture_data(n, n_features, n_components, seed):
    rng = np.random.default_rng(seed)
    means = 6.0 * rng.normal(size=(n_components, n_features))
    a = rng.normal(size=(n_components, n_features, n_features))
    covs = a @ a.transpose(0, 2, 1) / n_features + 0.3 * np.eye(n_features)
    counts = rng.multinomial(n, np.full(n_components, 1.0 / n_components))
    X = np.concatenate([rng.multivariate_normal(m, c, size=k)
                        for m, c, k in zip(means, covs, counts)])
    init_idx = rng.choice(n, n_components, replace=False)
    init = (np.full(n_components, 1.0 / n_components), X[init_idx].copy(),
            np.repeat(np.cov(X, rowvar=False)[None], n_components, axis=0))
    return X, init


def _precisions(covs):
    import scipy.linalg
    return np.stack([scipy.linalg.cho_solve(scipy.linalg.cho_factor(c), np.eye(len(c)))
                     for c in covs])


def _fit_pair(X, init, max_iter, tol):
    from sklearn.mixture import GaussianMixture
    w, mu, cov = init
    prec = _precisions(cov)

    def ours():
        return PNGaussianMixture(len(w), init="given", weights_init=w, means_init=mu,
                                 covariances_init=cov, max_iter=max_iter, tol=tol,
                                 reg=1e-6, reg_mode="add", standardize=False).fit(X)

    def ref():
        return GaussianMixture(len(w), covariance_type="full", weights_init=w, means_init=mu,
                               precisions_init=prec, max_iter=max_iter, tol=tol,
                               reg_covar=1e-6).fit(X)
    return ours, ref


def rows_mixture(quick=False):
    rows = []
    sizes = (2000, 20000) if quick else (2000, 200000)
    for n in sizes:
        for k in (5, 10):
            X, init = _mixture_data(n, 3, k, seed=k)
            repeats = 5 if n <= 20000 else 3
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                warnings.simplefilter("ignore", UserWarning)
                n_it = 10
                ours, ref = _fit_pair(X, init, n_it, 0.0)
                t_o = _median_time(ours, repeats) / n_it
                t_r = _median_time(ref, repeats) / n_it
                rows.append(Row(f"EM iteration, N={n}, D=3, K={k}", t_o, t_r,
                                "sklearn GaussianMixture", "per iteration"))
                ours, ref = _fit_pair(X, init, 300, 1e-6)
                mo, mr = ours(), ref()
                t_o = _median_time(ours, 3 if n <= 20000 else 1)
                t_r = _median_time(ref, 3 if n <= 20000 else 1)
                rows.append(Row(f"EM to convergence, N={n}, D=3, K={k}", t_o, t_r,
                                "sklearn GaussianMixture",
                                f"tol=1e-6, iterations {mo.n_iter_} vs {mr.n_iter_}"))
    return rows


# --------------------------------------------------------------------------- GMR
def rows_gmr(quick=False):
    import gmr
    rows = []
    rng = np.random.default_rng(0)
    k, f = 10, 4
    a = rng.normal(size=(k, f, f))
    covs = a @ a.transpose(0, 2, 1) / f + 0.1 * np.eye(f)
    w = rng.dirichlet(np.ones(k))
    mu = rng.normal(size=(k, f))
    model = gmr.GMM(k, priors=w, means=mu, covariances=covs)
    for n in (200, 100000):
        X = rng.normal(size=(n, 1))
        repeats = 200 if n == 200 else 5
        t_ref = _median_time(lambda: model.predict([0], X), repeats)
        t_full = _median_time(lambda: gmr_predict(w, mu, covs, X, [0], [1, 2, 3]), repeats)
        cond = gmr_condition(w, mu, covs, [0], [1, 2, 3])
        t_cached = _median_time(lambda: cond.predict(X), repeats)
        t_mean = _median_time(lambda: cond.predict(X, return_covariance=False), repeats)
        ref_name = "gmr GMM.predict (mean only)"
        rows.append(Row(f"GMR mean+cov, {n} queries, K={k}, 1->3", t_full, t_ref, ref_name,
                        "gmr_predict, incl. validation"))
        rows.append(Row(f"GMR mean+cov cached, {n} queries", t_cached, t_ref, ref_name,
                        "GMRConditioner.predict"))
        rows.append(Row(f"GMR mean only cached, {n} queries", t_mean, t_ref, ref_name, ""))
    return rows


# --------------------------------------------------------------------------- DMP generate
def rows_generate(quick=False):
    """A 200-point 3-D ``PNDMP.generate`` vs movement_primitives' DMP open-loop rollout.

    Both learn the same three 3-D demonstrations; ours includes GMR of the forcing term at
    every step (K = 10), its covariance, and the first-order-hold rollout; the reference is
    ``DMP.open_loop()`` with its default step function after ``imitate`` (RBF weights).
    """
    from movement_primitives.dmp import DMP

    from pndmp_core import PNDMP

    x = np.linspace(0.0, 1.0, 200)
    rng = np.random.default_rng(0)
    demos = [np.stack([np.sin(np.pi * x) + 0.05 * rng.normal(), x, x ** 2], axis=1)
             for _ in range(3)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = PNDMP(n_components=10, random_state=0).fit(demos, dt=1.0 / 199)
    start, goal = np.zeros(3), np.ones(3)
    ref = DMP(n_dims=3, execution_time=1.0, dt=1.0 / 199, n_weights_per_dim=10)
    ref.imitate(x, demos[0])
    ref.configure(start_y=start, goal_y=goal)
    repeats = 20 if quick else 200
    t_ref = _median_time(ref.open_loop, max(5, repeats // 10))
    rows = []
    for settle, note in ((False, "stops at x = 1"), (True, "settles past x = 1 (default)")):
        t = _median_time(lambda: model.generate(start, goal, settle=settle), repeats)
        n = len(model.generate(start, goal, settle=settle).t)
        rows.append(Row(f"PNDMP.generate 3-D, 200 steps -> {n} samples", t, t_ref,
                        "movement_primitives DMP.open_loop", note))
    return rows


ROWS = [rows_mixture, rows_gmr, rows_generate]


# --------------------------------------------------------------------------- report
def machine_info():
    lines = [f"python {platform.python_version()} on {platform.platform()}"]
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    lines.append(f"CPU: {cpu}, {os.cpu_count()} logical cores")
    import scipy
    versions = [f"numpy {np.__version__}", f"scipy {scipy.__version__}"]
    for mod in ("sklearn", "gmr"):
        try:
            versions.append(f"{mod} {__import__(mod).__version__}")
        except ImportError:
            pass
    lines.append(", ".join(versions))
    try:
        from threadpoolctl import threadpool_info
        for info in threadpool_info():
            lines.append("BLAS: {internal_api} {version}, {num_threads} threads, "
                         "architecture {arch}".format(arch=info.get("architecture"), **info))
    except ImportError:
        lines.append("BLAS: threadpoolctl not installed")
    env = {k: os.environ.get(k) for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")}
    lines.append("OPENBLAS_CORETYPE={OPENBLAS_CORETYPE}, OPENBLAS_L2_SIZE={OPENBLAS_L2_SIZE}"
                 .format(**env))
    return lines


def _fmt_time(t):
    if t < 1e-3:
        return f"{t * 1e6:9.1f} us"
    if t < 1:
        return f"{t * 1e3:9.2f} ms"
    return f"{t:9.3f} s "


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller N for a smoke run")
    parser.add_argument("--threads", type=int, default=None,
                        help="limit BLAS/OpenMP threads (threadpoolctl) for every row")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    for line in machine_info():
        print(line)
    try:
        load = os.getloadavg()
        print(f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
              "(other work on the machine inflates both columns)")
    except OSError:
        pass
    rows = []
    if args.threads is not None:
        from threadpoolctl import threadpool_limits
        print(f"BLAS/OpenMP limited to {args.threads} thread(s)")
        with threadpool_limits(args.threads):
            for fn in ROWS:
                rows.extend(fn(quick=args.quick))
    else:
        for fn in ROWS:
            rows.extend(fn(quick=args.quick))
    w = max(len(r.name) for r in rows)
    wr = max(len(r.reference_name) for r in rows)
    print()
    print(f"{'row':<{w}}  {'ours':>12}  {'reference':>12}  {'ratio':>6}  "
          f"{'reference is':<{wr}}  note")
    for r in rows:
        print(f"{r.name:<{w}}  {_fmt_time(r.ours):>12}  {_fmt_time(r.reference):>12}  "
              f"{r.ratio:6.2f}  {r.reference_name:<{wr}}  {r.note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
