"""Does a PNDMP refit move the Panda reach the way its informative negative asks?

The diagnostic behind the "Measured" notes of ``pndmp_sim_bridge.demos.obstacle_demo``. For
each demonstration seed it fits the obstacle demo's model (the reach demonstrations over the
grid box, in the transfer frame, amplitude scaling, lambda 0.6, no covariance cap), plans the
demo's reach, and refits once with one negative:

- ``down``: the plan displaced 8 mm down (into an obstacle below it) around mid-path, a
  raised-cosine window of half-width 30 samples (``informative_negative``, push 0.5 of a
  16 mm deficit): a refit that works lifts the plan;
- ``up``: the same displacement upwards: a refit that works lowers the plan;
- ``none``: the plan itself (spec 7: it should not move the plan much at all).

It prints the change of the plan's height at mid-path (mm) per seed. No simulator is
needed. Usage::

    .venv/bin/python docs/diagnostics/obstacle_response.py [--components K] [--reg R]
"""
import argparse
import copy
import warnings

import numpy as np

from pndmp_core.dagger import Contact, informative_negative
from pndmp_core.pndmp import PNDMP
from pndmp_sim_bridge import demos
from pndmp_sim_bridge._frame import TaskFrame
from pndmp_sim_bridge._scene import SceneConfig


def response(n_components, reg, seed, cfg):
    """Mid-path height change (mm) after one refit, per negative direction."""
    demo = demos._reach_demonstrations(6, seed, cfg)
    fdemos = [(t, TaskFrame(p[0], p[-1]).to_task(p)) for t, p in demo]
    base = PNDMP(n_components, negative_weight=0.6, amplitude_scaling=True,
                 covariance_cap=None, settle=False, reg=reg, random_state=seed).fit(fdemos)
    start = np.r_[cfg.cell_center(3), demos.OBSTACLE_REACH_HEIGHT]
    goal = np.r_[cfg.cell_center(5), demos.OBSTACLE_REACH_HEIGHT]
    frame = TaskFrame(start, goal)
    s0, g0 = frame.to_task(start), frame.to_task(goal)
    plan = base.generate(s0, g0)
    p = plan.position
    mid = len(p) // 2
    out = {}
    for name, direction in (("down", -1.0), ("up", 1.0), ("none", None)):
        model = copy.deepcopy(base)
        if direction is None:
            negative = p.copy()
        else:
            contact = Contact(mid, p[mid], np.array([0.0, 0.0, direction]), 0.016)
            negative = informative_negative(p, [contact], push=0.5, window=30)
        model.partial_fit(negatives=[{"times": plan.t, "positions": negative,
                                      "start": s0, "goal": g0}])
        out[name] = 1e3 * (model.generate(s0, g0).position[mid, 2] - p[mid, 2])
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--components", type=int, default=6)
    parser.add_argument("--reg", type=float, default=1e-6)
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore")
    cfg = SceneConfig()
    rows = [response(args.components, args.reg, seed, cfg) for seed in range(args.seeds)]
    print(f"K = {args.components}, reg = {args.reg:g}: mid-path height change (mm)")
    print(f"{'seed':>4}  {'down':>6}  {'up':>6}  {'none':>6}")
    for seed, r in enumerate(rows):
        print(f"{seed:>4}  {r['down']:6.2f}  {r['up']:6.2f}  {r['none']:6.2f}")
    mean = {k: np.mean([r[k] for r in rows]) for k in ("down", "up", "none")}
    print(f"{'mean':>4}  {mean['down']:6.2f}  {mean['up']:6.2f}  {mean['none']:6.2f}")


if __name__ == "__main__":
    main()
