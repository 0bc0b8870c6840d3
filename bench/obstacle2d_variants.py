"""obstacle2d (today's informative-negative DAgger loop) under the signed M-step's two covariances.

Runs ``pndmp_experiments.obstacle2d.run_obstacle2d`` (its four cases, seed ``--seed``,
no sensitivity grid, no figures) for the variants ``informative`` and ``no-trust-region``, each
with ``negative_covariance`` "signed" and "positive_scatter", and prints per variant the cases
ending collision-free within the shape bound, the iterations and the final shape RMSE. Usage::

    PYTHONPATH=$PWD .venv/bin/python bench/obstacle2d_variants.py [--seed S] [--out DIR]
"""
import argparse
import tempfile
import warnings

from pndmp_experiments import obstacle2d


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="output folder (default: a temporary one)")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    warnings.filterwarnings("ignore")
    names = []
    for base in ("informative", "no-trust-region"):
        model, dag = obstacle2d.VARIANTS[base]
        for cov in ("signed", "positive_scatter"):
            name = f"{base}/{cov}"
            obstacle2d.VARIANTS[name] = (dict(model, negative_covariance=cov), dag)
            names.append(name)
    out = args.out or tempfile.mkdtemp(prefix="obstacle2d-variants-")
    result = obstacle2d.run_obstacle2d(out, seed=args.seed, variants=tuple(names),
                                       sensitivity=None, plot=False)
    print(f"obstacle2d, seed {args.seed}, shape bound {result['shape_bound']}")
    print(f"{'variant':<34} {'solved':>6}  per case (status, iterations, shape RMSE)")
    for name in names:
        cases = result["variants"][name]["cases"]
        solved = sum(bool(c["success"]) for c in cases)
        detail = "  ".join(f"{c['status']},{c['n_iter']},{c['shape_rmse']:.2f}" for c in cases)
        print(f"{name:<34} {solved:>3}/{len(cases)}  {detail}", flush=True)


if __name__ == "__main__":
    main()
