"""The letters under the mixture-fit variants: does lambda = 0.5 move away and keep the letter?

For each letter (B, E, Q, T, X) and each variant (``init``, ``negative_covariance``,
``trust_region``) it makes the letters experiment's fit (10 positives, its 2 seeded negatives,
K = 10, lambda = 0.5, one PNEM step on the path at tol 1e-6, as
``pndmp_experiments.letters``) for ``--repeats`` initialisation seeds, and prints per
letter the means over repeats of:

- ``seg0``, ``seg``: RMSE to the negatives' deformed segments at lambda = 0 and 0.5 (larger
  at 0.5 means the plan moved away from the failure);
- ``near0``, ``near``: RMSE to the nearest positive at lambda = 0 and 0.5, and ``near/own``,
  ``near`` over the positives' own mean RMSE to their nearest other positive;
- ``cross``: self-crossings of the lambda = 0.5 letter, and ``cross+`` the most any positive
  has;
- ``fit s``: wall time of one fit, and ``stall``: fits whose last PNEM stalled.

Usage::

    PYTHONPATH=$PWD .venv/bin/python bench/mixture_variants.py [--repeats R] [--seed S]
        [--letters BEQTX] [--variant INIT,COV,KAPPA ...] [--extra "{'tol': 1e-6}"]

``--variant phase_bins,positive_scatter,none`` is one variant (KAPPA a float or "none");
the default compares the four phase-binned variants.
"""
import argparse
import ast
import time
import warnings

import numpy as np

from pndmp_core import PNDMP
from pndmp_core.demonstration import demo_positions, resample_path
from pndmp_experiments.letters import letter_task, trajectory_distances

#: the letters experiment's model settings (pndmp_experiments: EXPERIMENT_MODEL)
MODEL = dict(n_path_steps=1, path_tol=1e-6)


def model_seed(*keys):
    """The experiments' seed derivation (SeedSequence mixing of integer keys)."""
    return int(np.random.SeedSequence([int(k) for k in keys]).generate_state(1)[0])


def rmse(a, b):
    """RMSE of two paths after resampling ``b`` to ``a``'s length (as the experiments)."""
    return float(np.sqrt(np.mean(np.sum((a - resample_path(b, len(a))) ** 2, axis=1))))


def self_crossings(path):
    """Number of proper intersections between non-adjacent segments of a 2-D polyline."""
    a, b = path[:-1], path[1:]
    n = len(a)
    i, j = np.triu_indices(n, k=2)

    def orient(p, q, r):
        return np.sign((q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1])
                       - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0]))

    o1 = orient(a[i], b[i], a[j])
    o2 = orient(a[i], b[i], b[j])
    o3 = orient(a[j], b[j], a[i])
    o4 = orient(a[j], b[j], b[i])
    return int(np.sum((o1 * o2 < 0) & (o3 * o4 < 0)))


def _positive_stats(task):
    pos = [p for _, p in task["positives"]]
    own = []
    for k, p in enumerate(pos):
        own.append(min(rmse(p, q) for m, q in enumerate(pos) if m != k))
    return float(np.mean(own)), max(self_crossings(p) for p in pos)


def run_variant(letter, variant, repeats, seed, task, extra=None):
    init, cov, kappa = variant
    rows = []
    for r in range(repeats):
        t0 = time.perf_counter()
        model = PNDMP(10, negative_weight=0.5, n_points=200, init=init,
                      negative_covariance=cov, trust_region=kappa,
                      random_state=model_seed(seed, ord(letter[0]), r),
                      **dict(MODEL, **(extra or {})))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model.fit(task["positives"], task["negatives"])
        fit_s = time.perf_counter() - t0
        kw = dict(duration=task["duration"], n_points=200)
        y0 = demo_positions(model.generate(task["start"], task["goal"], negative_weight=0.0,
                                           **kw))
        yl = demo_positions(model.generate(task["start"], task["goal"], **kw))
        d0, dl = trajectory_distances(y0, task), trajectory_distances(yl, task)
        rows.append((d0["neg_segment"], dl["neg_segment"], d0["pos_nearest"],
                     dl["pos_nearest"], self_crossings(yl), fit_s,
                     bool(model.mixture_.stalled_)))
    return np.array(rows, dtype=float)


def _variant(text):
    init, cov, kappa = text.split(",")
    return init, cov, None if kappa.lower() == "none" else float(kappa)


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--letters", default="BEQTX")
    parser.add_argument("--variant", type=_variant, action="append")
    parser.add_argument("--extra", default="{}",
                        help="more PNDMP keyword arguments, a Python dict literal")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    variants = args.variant or [("phase_bins", c, k) for c in ("signed", "positive_scatter")
                                for k in (3.0, None)]
    extra = ast.literal_eval(args.extra)
    print(f"letters, lambda 0.5, K = 10, seed {args.seed}, {args.repeats} repeats (means), "
          f"extra {extra}")
    print(f"{'letter':<6} {'init':<10} {'covariance':<16} {'kappa':>5} {'seg0':>6} {'seg':>6} "
          f"{'near0':>6} {'near':>6} {'near/own':>8} {'cross':>5} {'cross+':>6} "
          f"{'fit s':>6} {'stall':>5}")
    for letter in args.letters:
        task = letter_task(letter, seed=args.seed)
        own, cross_pos = _positive_stats(task)
        for variant in variants:
            res = run_variant(letter, variant, args.repeats, args.seed, task, extra)
            m = res.mean(axis=0)
            kappa = "none" if variant[2] is None else f"{variant[2]:g}"
            print(f"{letter:<6} {variant[0]:<10} {variant[1]:<16} {kappa:>5} {m[0]:6.2f} "
                  f"{m[1]:6.2f} {m[2]:6.2f} {m[3]:6.2f} {m[3] / own:8.2f} {m[4]:5.1f} "
                  f"{cross_pos:>6d} {m[5]:6.2f} {int(res[:, 6].sum()):>5d}", flush=True)


if __name__ == "__main__":
    main()
