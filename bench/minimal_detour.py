"""The minimal detour's sensitivity to its own settings, on cases of the obstacles benchmark.

Run:  .venv/bin/python bench/minimal_detour.py [--cases SCENARIO:INDEX,...] [--seed 0]
      .venv/bin/python bench/minimal_detour.py --shape out/obstacles/obstacles_partial.jsonl

For each case (``obstacle_suite.case_specs(scenario, seed)[index]``) it solves the minimal
detour (:func:`pndmp_experiments.minimal_detour.case_detour`) with the benchmark's settings
(K = 32), then again with each variant: K = 20 and K = 48 control points; in 3-D also a
finite-difference step of 0.25 and 1 mm (0.5 mm in the benchmark) and a trust region of 5 and
20 mm (10 mm); in 2-D also the segments' problem alone (no waypoints' refinement on a box)
and the waypoints' alone from zero. Every row: cleared (by the case's executor), deformation
(RMSE to the lambda = 0 plan; mm in 3-D), its ratio to the benchmark setting's, QPs,
clearance evaluations, solve time; and the largest difference between two solves with the
benchmark setting (reproducibility). Timings are this machine's, under its load.

``--shape FILE`` instead reads a benchmark run's ``obstacles_partial.jsonl`` and compares, per
scenario (medians over the cases ``--method`` cleared), that method's final offset from the
lambda = 0 plan with the minimal detour's: the deformation ratio, the width of each offset
(the share of the motion's samples between the first and the last where ``|d|`` reaches
half its peak), the ratio of the peaks, the clearance beyond the detour's (the overshoot),
and the share of the method's mean square ``|d|^2`` along the start -> goal chord (retiming)
and where the detour does not move (``|d| < 1 %`` of its peak).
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
    parser.add_argument("--shape", metavar="FILE",
                        help="compare a run's final offsets instead (obstacles_partial.jsonl)")
    parser.add_argument("--method", default="PNDMP target", help="with --shape")
    return parser


def _width(d):
    idx = np.flatnonzero(d >= 0.5 * d.max())
    return (idx[-1] - idx[0] + 1) / len(d)


_LAMBDA0, _BUILT = {}, set()


def _lambda0(scenario, name, seed):
    """The lambda = 0 plan of the case ``name`` (built again: one fit, or one scene)."""
    from pndmp_experiments.minimal_detour import lambda0_plan
    from pndmp_experiments.obstacle_suite import build_case, case_specs

    for spec in case_specs(scenario, seed):
        if (scenario, name) in _LAMBDA0:
            break
        if spec in _BUILT:
            continue
        _BUILT.add(spec)
        case = build_case(spec)
        try:
            _LAMBDA0[(scenario, case.name)] = lambda0_plan(case)[1]
        finally:
            case.close()
    return _LAMBDA0[(scenario, name)]


def compare_shapes(path, method, seed=0):
    """Print the ``--shape`` table (module docstring) of a benchmark's partial file.

    The lambda = 0 plan is the drawing's ``p0``, or the lambda = 0 method's path, or (a run
    without either) the case built again at ``seed``.
    """
    import json

    from pndmp_experiments.minimal_detour import DETOUR

    rows = {}
    for line in open(path):
        if not line.strip():
            continue
        item = json.loads(line)
        recs = {r["method"]: r for r in item["records"]}
        d = item["drawing"]
        if method not in recs or DETOUR not in recs or not recs[method]["cleared"] \
                or not recs[DETOUR]["cleared"]:
            continue
        p0 = d.get("p0", d["paths"].get("GMR-DMP (lambda=0)"))
        if p0 is None:                   # a run before the drawings kept p0: rebuild it
            p0 = _lambda0(d["scenario"], d["name"], seed)
        p0 = np.asarray(p0)
        off_m = np.asarray(d["paths"][method]) - p0
        off_d = np.asarray(d["paths"][DETOUR]) - p0
        n_m, n_d = np.linalg.norm(off_m, axis=1), np.linalg.norm(off_d, axis=1)
        axis = (p0[-1] - p0[0]) / np.linalg.norm(p0[-1] - p0[0])
        still = n_d < 0.01 * n_d.max()
        scale = 1e3 if d["unit"] == "m" else 1.0
        rows.setdefault(d["scenario"], []).append([
            recs[method]["deformation_ratio_to_detour"], _width(n_m), _width(n_d),
            n_m.max() / n_d.max(),
            scale * (recs[method]["final_clearance"] - recs[DETOUR]["final_clearance"]),
            float(np.sum((off_m @ axis) ** 2) / np.sum(n_m ** 2)),
            float(np.sum(n_m[still] ** 2) / np.sum(n_m ** 2))])
    print(f"| scenario ({method}, cleared cases) | deformation / detour | width | detour's width"
          " | peak / detour's | clearance beyond the detour's | along the chord | where the "
          "detour is still |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for scenario, vals in rows.items():
        med = np.median(np.array(vals), axis=0)
        print(f"| {scenario} ({len(vals)}) | " + " | ".join(f"{v:.3g}" for v in med) + " |")
    return 0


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
    if args.shape:
        return compare_shapes(args.shape, args.method, args.seed)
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
