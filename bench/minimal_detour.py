"""The minimal detour's sensitivity to its own settings, on cases of the obstacles benchmark.

Run:  .venv/bin/python bench/minimal_detour.py [--cases SCENARIO:INDEX,...] [--seed 0]

For each case (``obstacle_suite.case_specs(scenario, seed)[index]``) it solves the minimal
detour (:func:`pndmp_experiments.minimal_detour.case_detour`) with the benchmark's settings
(K = 32), then again with each variant: K = 20 and K = 48 control points; in 3-D also a
finite-difference step of 0.25 and 1 mm (0.5 mm in the benchmark) and a trust region of 5 and
20 mm (10 mm); in 2-D also the segments' problem alone (no waypoints' refinement on a box)
and the waypoints' alone from zero. Every row: cleared (by the case's executor), deformation
(RMSE to the lambda = 0 plan; mm in 3-D), its ratio to the benchmark setting's, QPs,
clearance evaluations, solve time; and the largest difference between two solves with the
benchmark setting (reproducibility). Timings are this machine's, under its load.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

DEFAULT_CASES = ("obstacle2d:0,graded2d-inside:4,graded2d-outside:4,box2d-inside:13,"
                 "pillar:2,panda-reach:0")


def build_parser():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=DEFAULT_CASES,
                        help="comma-separated SCENARIO:INDEX (index into case_specs)")
    parser.add_argument("--seed", type=int, default=0, help="the benchmark's base seed")
    return parser


def _variants(case):
    if case.unit == "m":
        return [("K = 20", dict(n_control=20)), ("K = 48", dict(n_control=48)),
                ("fd step 0.25 mm", dict(fd_step=2.5e-4)), ("fd step 1 mm", dict(fd_step=1e-3)),
                ("trust region 5 mm", dict(trust_region=5e-3)),
                ("trust region 20 mm", dict(trust_region=2e-2))]
    out = [("K = 20", dict(n_control=20)), ("K = 48", dict(n_control=48))]
    if case.shape.get("kind") == "box":
        out += [("segments only", dict(segments=True)),
                ("waypoints only, from zero", dict(segments=False))]
    return out


def main(argv=None):
    args = build_parser().parse_args(argv)
    from pndmp_experiments.minimal_detour import case_detour, lambda0_plan
    from pndmp_experiments.obstacle_suite import build_case, case_specs

    print("| case | setting | cleared | deformation | / K = 32 | QPs | evaluations | s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for item in args.cases.split(","):
        scenario, index = item.strip().split(":")
        case = build_case(case_specs(scenario, args.seed)[int(index)])
        try:
            times, p0 = lambda0_plan(case)
            scale = 1e3 if case.unit == "m" else 1.0
            label = f"{scenario} {case.name}"
            base = case_detour(case, times, p0)
            again = case_detour(case, times, p0)
            rows = [("benchmark (K = 32)", base)]
            for name, kw in _variants(case):
                t0 = time.perf_counter()
                rows.append((name, case_detour(case, times, p0, **kw)))
                rows[-1][1].solve_time = time.perf_counter() - t0
            for name, r in rows:
                print(f"| {label} | {name} | {'yes' if r.cleared else 'no'} | "
                      f"{scale * r.deformation:.4g} | {r.deformation / base.deformation:.4f} | "
                      f"{r.n_iter} | {r.n_evaluations} | {r.solve_time:.2f} |", flush=True)
            diff = float(np.max(np.abs(again.path - base.path)))
            print(f"| {label} | re-solve: largest difference | | {scale * diff:.3g} | | | | |",
                  flush=True)
        finally:
            case.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
