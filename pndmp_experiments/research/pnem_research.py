"""PNEM research measurements (not tests): how often the safeguards act, and what they cost.

Run:  .venv/bin/python -m pndmp_experiments.research.pnem_research [--seeds N] [--out results.json]

A. Letters B, E, Q, T, X (10 positives, 2 seeded local-deformation negatives from
   ``make_letter_negatives``; force samples ``[s, s f]`` exactly as ``PNDMP`` builds them):
   for lambda in {0.3, 0.6, 0.9} and covariance_cap in {0.25, None}, the share of PNEM fits in
   which the covariance cap engaged, backtracking triggered, the trust region projected a
   mean, and the fit stalled; iterations and wall time.
B. A 2D toy obstacle case: positives y = a sin(pi x) from (0, 0) to (1, 0), a in [0.15, 0.35];
   (x progresses as x + b sin(2 pi x), |b| < 0.03), an unmodelled disc obstacle (radius 0.07)
   just above the mean path; one negative = the mean demonstration
   displaced into the obstacle over a wide window (method 7.3). PNDMP is fitted with the
   negative for covariance_cap in {0.25, None} x negative_weighting in {"posterior",
   "density"} and lambda in {0.3, 0.6, 0.9}; reported: clearance of the generated path
   (> 0 = collision-free), RMSE to the nearest positive demonstration, stalls.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings

import numpy as np

from pndmp_core.datasets import load_letters, make_letter_negatives
from pndmp_core.mixture import ConvergenceWarning, PNGaussianMixture
from pndmp_core.pndmp import PNDMP

LETTERS = ("B", "E", "Q", "T", "X")
LAMBDAS = (0.3, 0.6, 0.9)


def letter_samples(letter, seed):
    """Positive and negative force samples [s, s f] (n, 3) as PNDMP builds them."""
    pos = load_letters(letter, n_demos=10)
    neg, _ = make_letter_negatives(pos, 2, random_state=seed)
    model = PNDMP(n_components=1).fit(pos)          # settings and samples only
    U = np.vstack(model.positive_samples_)
    V = np.vstack(model.force_samples(neg))
    return U, V


def part_a(n_seeds, n_components=6):
    rows = []
    for letter in LETTERS:
        for seed in range(n_seeds):
            U, V = letter_samples(letter, seed)
            for lam in LAMBDAS:
                for cap in (0.25, None):
                    t0 = time.perf_counter()
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", ConvergenceWarning)
                        m = PNGaussianMixture(n_components, negative_weight=lam,
                                              covariance_cap=cap, random_state=seed,
                                              max_iter=300).fit(U, V)
                    rows.append(dict(letter=letter, seed=seed, lam=lam, cap=cap,
                                     cap_engaged=m.cap_engaged_, backtracks=m.n_backtracks_,
                                     trust=m.trust_engaged_, stalled=m.stalled_,
                                     converged=m.converged_, n_iter=m.n_iter_,
                                     init_cycled=m.init_cycled_,
                                     stall_safeguards=m.stall_safeguards_,
                                     seconds=time.perf_counter() - t0))
    return rows


def _stall_share(rows, key):
    """Among stalled fits, the share whose failed M-step had safeguard ``key`` active."""
    stalled = [r for r in rows if r["stalled"]]
    if not stalled:
        return float("nan")
    return sum(r["stall_safeguards"][key] > 0 for r in stalled) / len(stalled)


def summarise_a(rows):
    out = []
    for lam in LAMBDAS:
        for cap in (0.25, None):
            sel = [r for r in rows if r["lam"] == lam and r["cap"] == cap]
            n = len(sel)
            out.append(dict(
                lam=lam, cap=cap, fits=n,
                cap_engaged=sum(r["cap_engaged"] > 0 for r in sel) / n,
                backtracked=sum(r["backtracks"] > 0 for r in sel) / n,
                trust=sum(r["trust"] > 0 for r in sel) / n,
                stalled=sum(r["stalled"] for r in sel) / n,
                converged=sum(r["converged"] for r in sel) / n,
                init_cycled=sum(r["init_cycled"] for r in sel) / n,
                stall_floor=_stall_share(sel, "mass_floor"),
                stall_cap=_stall_share(sel, "covariance_cap"),
                stall_trust=_stall_share(sel, "trust_region"),
                mean_iter=float(np.mean([r["n_iter"] for r in sel])),
                mean_seconds=float(np.mean([r["seconds"] for r in sel]))))
    return out


def toy_case(seed, n_demos=10, n_points=200):
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.0, n_points)
    amps = rng.uniform(0.15, 0.35, n_demos)
    wobble = rng.uniform(-0.03, 0.03, n_demos)      # progress along x varies a little too
    pos = [np.column_stack([x + b * np.sin(2 * np.pi * x), a * np.sin(np.pi * x)])
           for a, b in zip(amps, wobble)]
    mean_amp = amps.mean()
    centre = np.array([0.5 + rng.uniform(-0.05, 0.05), mean_amp + 0.03])
    radius = 0.07
    # the mean demonstration displaced into the obstacle (+y), over a wide window
    y_mean = mean_amp * np.sin(np.pi * x)
    bump = np.exp(-0.5 * ((x - centre[0]) / 0.08) ** 2)
    neg = [np.column_stack([x, y_mean + 0.1 * bump])]
    return pos, neg, centre, radius


def clearance(path, centre, radius):
    return float(np.min(np.linalg.norm(path - centre, axis=1)) - radius)


def part_b(n_seeds, n_components=6, trust_region=3.0):
    rows = []
    for seed in range(n_seeds):
        pos, neg, centre, radius = toy_case(seed)
        base = PNDMP(n_components=n_components, random_state=seed, settle=False).fit(pos)
        traj0 = base.generate([0.0, 0.0], [1.0, 0.0])
        c0 = clearance(traj0.position, centre, radius)
        for cap in (0.25, None):
            for weighting in ("posterior", "density"):
                for lam in LAMBDAS:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", ConvergenceWarning)
                        model = PNDMP(n_components=n_components, negative_weight=lam,
                                      covariance_cap=cap, negative_weighting=weighting,
                                      trust_region=trust_region, random_state=seed,
                                      settle=False).fit(pos, neg)
                    traj = model.generate([0.0, 0.0], [1.0, 0.0])
                    p = traj.position
                    rmse = min(float(np.sqrt(np.mean(np.sum((p - d) ** 2, axis=1))))
                               for d in pos)
                    m = model.mixture_
                    rows.append(dict(seed=seed, cap=cap, weighting=weighting, lam=lam,
                                     clearance0=c0,
                                     clearance=clearance(p, centre, radius), rmse=rmse,
                                     stalled=bool(m.stalled_), backtracks=m.n_backtracks_,
                                     n_iter=m.n_iter_, stall_safeguards=m.stall_safeguards_,
                                     cap_engaged=m.cap_engaged_))
    return rows


def summarise_b(rows):
    out = []
    for cap in (0.25, None):
        for weighting in ("posterior", "density"):
            for lam in LAMBDAS:
                sel = [r for r in rows if r["cap"] == cap and r["weighting"] == weighting
                       and r["lam"] == lam]
                out.append(dict(cap=cap, weighting=weighting, lam=lam, cases=len(sel),
                                solved=sum(r["clearance"] > 0 for r in sel),
                                baseline_solved=sum(r["clearance0"] > 0 for r in sel),
                                mean_clearance=float(np.mean([r["clearance"] for r in sel])),
                                mean_rmse=float(np.mean([r["rmse"] for r in sel])),
                                stalled=sum(r["stalled"] for r in sel)))
    return out


def _print_table(rows):
    if not rows:
        return
    keys = list(rows[0])
    print("  ".join(f"{k:>12}" for k in keys))
    for r in rows:
        cells = []
        for k in keys:
            v = r[k]
            cells.append(f"{v:12.3f}" if isinstance(v, float) else f"{str(v):>12}")
        print("  ".join(cells))


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", default=None, help="write all rows as JSON here")
    parser.add_argument("--part", choices=("a", "b", "both"), default="both")
    parser.add_argument("--trust-region", default="3.0",
                        help="kappa for part B, or 'none' to disable the trust region")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    result = {}
    if args.part in ("a", "both"):
        rows = part_a(args.seeds)
        result["letters"] = dict(rows=rows, summary=summarise_a(rows))
        print("A. letters B E Q T X, K = 6, shares of fits")
        _print_table(result["letters"]["summary"])
    if args.part in ("b", "both"):
        kappa = None if args.trust_region.lower() == "none" else float(args.trust_region)
        rows = part_b(args.seeds, trust_region=kappa)
        result["toy"] = dict(rows=rows, summary=summarise_b(rows))
        print(f"B. 2D toy obstacle, K = 6, trust_region = {kappa}")
        _print_table(result["toy"]["summary"])
    if args.out:
        if os.path.exists(args.out):
            print(f"pnem_research: error: output exists: {args.out}")
            return 1
        with open(args.out, "w") as fh:
            json.dump(result, fh, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
