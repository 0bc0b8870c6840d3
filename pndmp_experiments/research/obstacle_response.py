"""Does a PNDMP refit move the Panda reach the way its informative negative asks?

The diagnostic behind docs/decisions.md, "Obstacle demo (3-D)". For each demonstration seed it
fits the obstacle demo's model (the reach demonstrations over the grid box, in the transfer
frame, amplitude scaling, lambda 0.6, no covariance cap), plans the demo's reach, and refits
once with one negative:

- ``down``: the plan displaced 8 mm down (into an obstacle below it) around mid-path, a
  raised-cosine window of half-width 30 samples (``informative_negative``, push 0.5 of a
  16 mm deficit): a refit that works lifts the plan;
- ``up``: the same displacement upwards: a refit that works lowers the plan;
- ``none``: the plan itself (method 7.2: it should not move the plan much at all).

It prints the change of the plan's height at mid-path (mm) per seed. With ``--sweep`` it
instead refits once per displacement (2 to 32 mm down, seed 0) and prints the lift each one
gives: a well-behaved refit lifts more for a deeper negative. No simulator is needed. Usage::

    .venv/bin/python -m pndmp_experiments.research.obstacle_response [--components K] [--reg R]
        [--sweep] [--height-only] [--demos N] [--init phase_bins|pnkmeans|kmeans]
        [--negative-covariance signed|positive_scatter] [--trust-region KAPPA|none]
        [--extra "{'mass_floor': 0.5}"]
"""
import argparse
import ast
import copy
import warnings

import numpy as np

from pndmp_core.dagger import Contact, informative_negative
from pndmp_core.pndmp import PNDMP
from pndmp_sim_bridge import demos
from pndmp_sim_bridge import SceneConfig, TaskFrame


def _setup(args, seed, cfg):
    """The demo's model, its task (in the transfer frame) and its plan.

    ``args``: the parsed command line (components, reg, demos, height_only, extra).
    """
    dims = [2] if args.height_only else [0, 1, 2]      # task-frame dimensions modelled
    demo = demos.reach_demonstrations(args.demos, seed, cfg)
    fdemos = [(t, TaskFrame(p[0], p[-1]).to_task(p)[:, dims]) for t, p in demo]
    options = dict(init=args.init, negative_covariance=args.negative_covariance,
                   trust_region=args.trust_region)
    options.update(ast.literal_eval(args.extra))
    base = PNDMP(args.components, negative_weight=0.6, amplitude_scaling=True,
                 covariance_cap=None, settle=False, reg=args.reg, random_state=seed,
                 **options).fit(fdemos)
    start = np.r_[cfg.cell_center(3), demos.OBSTACLE_REACH_HEIGHT]
    goal = np.r_[cfg.cell_center(5), demos.OBSTACLE_REACH_HEIGHT]
    frame = TaskFrame(start, goal)
    s0, g0 = frame.to_task(start)[dims], frame.to_task(goal)[dims]
    return base, s0, g0, base.generate(s0, g0)


def _vertical(sign, n_dims):
    """Unit vector along the height (the last modelled dimension), times ``sign``."""
    v = np.zeros(n_dims)
    v[-1] = sign
    return v


def _refit(base, s0, g0, plan, negative):
    model = copy.deepcopy(base)
    model.partial_fit(negatives=[{"times": plan.t, "positions": negative,
                                  "start": s0, "goal": g0}])
    mid = len(plan.position) // 2
    return 1e3 * (model.generate(s0, g0).position[mid, -1] - plan.position[mid, -1])


def _trust_region(text):
    """``--trust-region`` value: a positive float, or "none" (no trust region)."""
    return None if text.lower() == "none" else float(text)


def sweep(args, cfg, displacements_mm=(2, 4, 8, 12, 16, 24, 32)):
    """Mid-path lift (mm) after one refit, per downward displacement of the negative (mm)."""
    base, s0, g0, plan = _setup(args, 0, cfg)
    p = plan.position
    mid = len(p) // 2
    out = {}
    for d in displacements_mm:
        contact = Contact(mid, p[mid], _vertical(-1.0, p.shape[1]), 1e-3 * d)
        negative = informative_negative(p, [contact], push=1.0, window=30)
        out[d] = _refit(base, s0, g0, plan, negative)
    return out


def response(args, seed, cfg):
    """Mid-path height change (mm) after one refit, per negative direction."""
    base, s0, g0, plan = _setup(args, seed, cfg)
    p = plan.position
    mid = len(p) // 2
    out = {}
    for name, direction in (("down", -1.0), ("up", 1.0), ("none", None)):
        if direction is None:
            negative = p.copy()
        else:
            contact = Contact(mid, p[mid], _vertical(direction, p.shape[1]), 0.016)
            negative = informative_negative(p, [contact], push=0.5, window=30)
        out[name] = _refit(base, s0, g0, plan, negative)
    return out


def _label(args):
    return (f"K = {args.components}, reg = {args.reg:g}, init = {args.init}, "
            f"negative_covariance = {args.negative_covariance}, "
            f"trust_region = {args.trust_region}")


def build_parser():
    """The command line of this script (importable, so that the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--components", type=int, default=6)
    parser.add_argument("--reg", type=float, default=1e-6)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--sweep", action="store_true")
    parser.add_argument("--demos", type=int, default=6, help="number of demonstrations")
    parser.add_argument("--height-only", action="store_true",
                        help="model the height alone (a 1-D DMP of z)")
    parser.add_argument("--init", default="phase_bins",
                        choices=("phase_bins", "pnkmeans", "kmeans"),
                        help="initialisation of the lambda = 0 fit (default: phase_bins)")
    parser.add_argument("--negative-covariance", default="signed",
                        choices=("signed", "positive_scatter"),
                        help="covariance of the signed M-step (default: signed)")
    parser.add_argument("--trust-region", type=_trust_region, default=3.0,
                        help="kappa, or 'none' (default: 3)")
    parser.add_argument("--extra", default="{}",
                        help="more PNDMP keyword arguments, a Python dict literal")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    warnings.filterwarnings("ignore")
    cfg = SceneConfig()
    if args.sweep:
        lift = sweep(args, cfg)
        print(f"{_label(args)}, seed 0: negative displaced down by (mm) -> mid-path lift (mm)"
              " [efficiency = lift / displacement]")
        print("  ".join(f"{d}: {v:+.2f} [{v / d:.2f}]" for d, v in lift.items()))
        return
    rows = [response(args, seed, cfg) for seed in range(args.seeds)]
    print(f"{_label(args)}: mid-path height change (mm), negatives 8 mm down / up / the plan")
    print(f"{'seed':>4}  {'down':>6}  {'up':>6}  {'none':>6}")
    for seed, r in enumerate(rows):
        print(f"{seed:>4}  {r['down']:6.2f}  {r['up']:6.2f}  {r['none']:6.2f}")
    mean = {k: np.mean([r[k] for r in rows]) for k in ("down", "up", "none")}
    print(f"{'mean':>4}  {mean['down']:6.2f}  {mean['up']:6.2f}  {mean['none']:6.2f}")


if __name__ == "__main__":
    main()
