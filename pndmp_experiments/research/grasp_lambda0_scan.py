"""Which grid-box pairs collide at lambda = 0, per seed (no DAgger, no physics).

For each seed: the grasp demo's lambda = 0 models of that seed, and for each of the 72 ordered
(from, to) cell pairs the task of ``grasp_task`` (bottle at the front of its cell, the seed's
jitter and yaw) executed once, kinematically, with the demo's safety margin. Prints one line
per pair and a summary per seed (how many collide, the smallest clearance). Usage::

    .venv/bin/python -m pndmp_experiments.research.grasp_lambda0_scan --seeds 0,1,2
"""
from __future__ import annotations

import argparse
import warnings

from pndmp_experiments.grasp_grid import ALL_PAIRS
from pndmp_sim_bridge.demos.grasp import fit_grasp_models, grasp_task, lambda0_transfer


def scan(seed):
    """``[(from, to, collides, min clearance m), ...]`` over the 72 pairs for ``seed``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        models = fit_grasp_models(0.0, 8, seed)
    out = []
    for a, b in ALL_PAIRS:
        rec = lambda0_transfer(grasp_task(a, b, seed), models, seed=seed)
        out.append((a, b, rec["collides"], rec["iterations"][0]["min_clearance"]))
        print(f"seed {seed} pair {a} -> {b}: {'collides' if out[-1][2] else 'clears'} "
              f"(min clearance {1e3 * out[-1][3]:.2f} mm)", flush=True)
    return out


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0", help="comma-separated seeds (default: 0)")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    rows = []
    for seed in (int(s) for s in args.seeds.split(",")):
        res = scan(seed)
        hit = [f"{a}->{b}" for a, b, c, _ in res if c]
        listed = ": " + ", ".join(hit) if hit else ""
        rows.append(f"seed {seed}: {len(hit)}/72 collide at lambda = 0 (smallest clearance "
                    f"{1e3 * min(r[3] for r in res):.2f} mm){listed}")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
