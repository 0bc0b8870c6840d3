"""DAgger iteration wall time in the 3-D obstacle demo (issue 9's bound: at most 1 s).

Run:  .venv/bin/python bench/dagger.py  [--seeds 0,1,2,3,4] [--max-iter 8] [--repeats 1]

For each seed it runs ``pndmp demo obstacle``'s loop (the target negatives, PyBullet Panda,
kinematic playback; :func:`pndmp_sim_bridge.demos.obstacle.obstacle_demo`) and prints one row:
whether it cleared, in how many iterations, and the wall time of a *failed* iteration (plan +
playback + refit, the refit with the guard's line search) as median and max, its refit part,
and, as the reference measured in the same run, one fit of the PNDMP model on the
demonstrations (``timings["fit"]`` / 2: the demo fits the lambda = 0.6 and lambda = 0 models).
The last iteration of a cleared run has no refit and is left out. The bound is checked on the
max of each seed; ``--repeats R`` runs the whole table R times in a row (this VM's speed
drifts) and ends with the number of runs in which every seed kept the bound.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
import warnings

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pndmp_sim_bridge.demos.obstacle import obstacle_demo  # noqa: E402

BOUND_S = 1.0


def _seeds(text):
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds must be comma-separated integers, got "
                                         f"{text!r}") from None
    if not seeds:
        raise argparse.ArgumentTypeError("give at least one seed")
    return seeds


def build_parser():
    """Return the command line of this benchmark (importable, so the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=_seeds, default=[0, 1, 2, 3, 4],
                        help="comma-separated demo seeds (default 0,1,2,3,4)")
    parser.add_argument("--max-iter", type=int, default=8,
                        help="DAgger iterations per seed (default 8)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="runs of the whole table in a row (default 1)")
    return parser


def _run_table(seeds, max_iter):
    """One table over ``seeds``; returns how many seeds kept the bound."""
    load = os.getloadavg()
    print(f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; "
          f"{os.cpu_count()} CPUs; seeds {','.join(map(str, seeds))}")
    print(f"{'seed':>4}  {'cleared':>7}  {'iter':>4}  {'failed iteration s (median / max)':>34}"
          f"  {'refit s (median / max)':>23}  {'one fit s (ref)':>15}  {'max / ref':>9}")
    within = 0
    for seed in seeds:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = obstacle_demo(seed=seed, max_iter=max_iter)
        failed = [it for it in result["iterations"] if not it["success"]]
        walls = [it["wall_time"] for it in failed] or [float("nan")]
        refits = [it["refit_time"] for it in failed] or [float("nan")]
        one_fit = result["timings"]["fit"] / 2.0
        top = max(walls)
        within += top <= BOUND_S
        print(f"{seed:>4}  {str(result['success']):>7}  {result['n_iter']:>4}  "
              f"{statistics.median(walls):>17.2f} / {top:<14.2f}  "
              f"{statistics.median(refits):>11.2f} / {max(refits):<9.2f}  {one_fit:>15.2f}  "
              f"{top / one_fit:>9.2f}   ({time.perf_counter() - t0:.0f} s)", flush=True)
    load = os.getloadavg()
    print(f"bound (issue 9): a DAgger iteration <= {BOUND_S:g} s: {within} of "
          f"{len(seeds)} seeds (max of their failed iterations)")
    print(f"load average at the end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return within


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, got {args.repeats}")
    kept = 0
    for run in range(args.repeats):
        if args.repeats > 1:
            print(f"\nrun {run + 1} of {args.repeats}")
        kept += _run_table(args.seeds, args.max_iter) == len(args.seeds)
    if args.repeats > 1:
        print(f"\nevery seed within {BOUND_S:g} s in {kept} of {args.repeats} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
