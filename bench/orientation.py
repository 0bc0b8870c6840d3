"""Orientation benchmark: PNDMP's quaternion DMP beside movement_primitives' CartesianDMP.

Run:  .venv/bin/python bench/orientation.py  [--seeds 5] [--demos 5] [--noise 0.1]

Data, per seed (``--seeds`` families): ``--demos`` demonstrations of a hand turn, 200 samples
over 2 s, quaternions in ROS order (x, y, z, w): a minimum-jerk rotation by 90 +- 3 degrees
(uniform) about an axis tilted 30 degrees from the vertical (each demonstration's axis and
start jittered by 2 degrees), from the gripper pointing down, with ``--noise`` degrees of white
rotation noise per sample; the positions are a 0.3 m minimum-jerk reach (they do not enter
the orientation).

Methods, every one on the same data in the same run:

- ``PNDMP``: ``PNDMP(n_components=10).fit(demos)`` with the orientations inside the
  demonstrations; plans by ``generate`` (positions settle, the orientation follows their
  grid). ``PNDMP euler`` is the same with ``integrator="euler"``.
- ``OrientationGMR, interp edges``: the orientation part alone with the positions' end
  treatment of the Savitzky-Golay derivatives (``edges="interp"``; PNDMP's is ``"mirror"``).
- ``OrientationGMR K=5 / 15``: the orientation part alone with another number of components
  (PNDMP uses its ``n_components``, 10).
- ``ours + RBF ridge``: our quaternion DMP (extraction, rollout) with CartesianDMP's forcing
  regression instead of GMR: its 10 normalised Gaussian basis functions of the phase
  (``ForcingTerm``, overlap 0.8), least squares on all demonstrations' applied forcing.
- ``CartesianDMP``: ``movement_primitives.dmp.CartesianDMP(execution_time=2, dt=T/199,
  n_weights_per_dim=10)``, ``imitate`` on each demonstration and the weights averaged over
  them (= least squares on all, the same data as PNDMP), its default gains
  (alpha 25, beta 6.25: K = 156.25, D = 25); ``CartesianDMP K=100`` with ours (alpha 20, beta
  5); ``CartesianDMP per demo``: each demonstration reproduced by the DMP fitted to it alone
  (a lower bound, not the same data).

Columns: ``repro``: mean angular distance of the reproduction (the demonstration's own start
and goal orientations, 200 samples) to the demonstration, degrees, averaged over
demonstrations and seeds; ``goal x=1`` / ``goal end``: the largest angle to the goal at x = 1
and at the end of the plan (PNDMP's settled grid; CartesianDMP run to the same time); ``new
goal end``: the same for 5 goals per seed, each the mean goal turned by 45 degrees about a
random axis; ``tail max``: the largest angle to the goal from x = 1 to the end (the excursion
while settling), over every task; ``|q|-1``: the largest deviation from unit norm; ``min
dot``: the smallest dot product of consecutive quaternions; ``ms``: one orientation rollout
of 200 steps (ours: the Python loop; CartesianDMP: its Cython quaternion step at int_dt =
1 ms, 2000 substeps, each calling its Python forcing term), best of 20. A last line times
``PNDMP.generate`` with and without orientation.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pndmp_core import PNDMP  # noqa: E402
from pndmp_core.dmp import (OrientationGMR, extract_orientation_forcing,  # noqa: E402
                            make_sign_continuous, mean_quaternion, orientation_rollout,
                            quaternion_distance, quaternion_exp, quaternion_multiply)

N_SAMPLES, DURATION = 200, 2.0
TILT = np.deg2rad(30.0)
AXIS = np.array([0.0, np.sin(TILT), np.cos(TILT)])
DOWN = np.array([1.0, 0.0, 0.0, 0.0])                       # half a turn about x


def build_parser():
    """Return the command line of this benchmark (importable, so the docs test can check it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="demonstration families (5)")
    parser.add_argument("--demos", type=int, default=5, help="demonstrations per family (5)")
    parser.add_argument("--noise", type=float, default=0.1,
                        help="white rotation noise per sample, degrees (0.1)")
    return parser


def turn_family(seed, n_demos, noise):
    """``n_demos`` demonstrations ``(times, positions (200, 3), quaternions (200, 4))``."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, DURATION, N_SAMPLES)
    x = t / DURATION
    mj = 10 * x**3 - 15 * x**4 + 6 * x**5
    demos = []
    for _ in range(n_demos):
        angle = np.deg2rad(90.0 + rng.uniform(-3.0, 3.0))
        axis = AXIS + np.deg2rad(2.0) * rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        start = quaternion_multiply(quaternion_exp(0.5 * np.deg2rad(2.0) * rng.normal(size=3)),
                                    DOWN)
        q = quaternion_multiply(quaternion_exp(0.5 * angle * mj[:, None] * axis), start)
        q = quaternion_multiply(
            quaternion_exp(0.5 * np.deg2rad(noise) * rng.normal(size=(N_SAMPLES, 3))), q)
        p = np.column_stack([0.3 * mj, 0.05 * np.sin(np.pi * x), 0.3 - 0.1 * mj])
        p = p + 0.01 * rng.normal(size=3)
        demos.append((t, p, q))
    return demos


def new_goals(seed, goal, n=5):
    rng = np.random.default_rng(1000 + seed)
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return [quaternion_multiply(quaternion_exp(0.5 * np.deg2rad(45.0) * a), goal) for a in axes]


def best_ms(fn, repeats=20):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return 1e3 * best


# --- candidates: each answers  run(start_q, goal_q, times, duration) -> orientations (n, 4) --

class Ours:
    """PNDMP (or its OrientationGMR part, or our DMP with another forcing regression)."""

    def __init__(self, demos, kind, n_components=10):
        self.kind = kind
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            if kind in ("PNDMP", "PNDMP euler"):
                self.model = PNDMP(n_components, integrator="euler" if "euler" in kind
                                   else "foh").fit(demos)
                self.orientation = self.model.orientation_
            else:
                edges = "interp" if kind == "interp edges" else "mirror"
                self.orientation = OrientationGMR(n_components, edges=edges).fit(
                    [d[0] for d in demos], [d[2] for d in demos])
                if kind == "ours + RBF ridge":
                    self._rbf(demos)
            self.fit_s = time.perf_counter() - t0
        self.method = "euler" if "euler" in kind else "splitting"

    def _rbf(self, demos):
        from movement_primitives.dmp._canonical_system import canonical_system_alpha
        from movement_primitives.dmp._dmp import ridge_regression
        from movement_primitives.dmp._forcing_term import ForcingTerm

        t = demos[0][0]
        self.term = ForcingTerm(3, 10, t[-1], t[0], 0.8, canonical_system_alpha(0.01, t[-1], 0.0))
        X = self.term.design_matrix(t)                                 # (10, n), includes s
        A = [extract_orientation_forcing(d[0], d[2], self.orientation.settings_).applied
             for d in demos]
        self.weights = ridge_regression(np.hstack([X] * len(demos)), np.vstack(A), 0.0)

    def plan(self, demo_start, demo_goal, start_q, goal_q):
        """PNDMP's plan: its times (settling tail included) and orientations (PNDMP only)."""
        tr = self.model.generate(demo_start, demo_goal, DURATION, N_SAMPLES,
                                 start_orientation=start_q, goal_orientation=goal_q)
        return tr.t, tr.orientation

    def run(self, start_q, goal_q, times):
        if self.kind.startswith("PNDMP"):
            return self.orientation.generate(times, start_q, goal_q, duration=DURATION,
                                             method=self.method).orientation
        if self.kind == "ours + RBF ridge":
            x = (times - times[0]) / DURATION
            n = int(np.count_nonzero(x <= 1.0 + 1e-9))
            a = (self.weights @ self.term.design_matrix(times[:n])).T
            tail = a[-1] * np.exp(-self.orientation.settings_.alpha_s * (x[n:] - 1.0))[:, None]
            return orientation_rollout(start_q, goal_q, times, np.concatenate([a, tail]),
                                       self.orientation.settings_, duration=DURATION).orientation
        return self.orientation.generate(times, start_q, goal_q, duration=DURATION).orientation


def _wxyz(q):
    return np.asarray(q)[..., [3, 0, 1, 2]]


def _xyzw(q):
    return np.asarray(q)[..., [1, 2, 3, 0]]


class Cartesian:
    """movement_primitives' CartesianDMP (orientation part), weights averaged over the demos."""

    def __init__(self, demos, alpha=25.0, beta=6.25, per_demo=False):
        from movement_primitives.dmp import CartesianDMP

        t0 = time.perf_counter()
        t = demos[0][0]
        self.dmps = []
        for _, p, q in demos:
            dmp = CartesianDMP(execution_time=DURATION, dt=t[1] - t[0], n_weights_per_dim=10,
                               alpha_y=alpha, beta_y=beta)
            dmp.imitate(t, np.hstack([p, _wxyz(make_sign_continuous(q))]))
            self.dmps.append(dmp)
        self.mean_weights = np.mean([d.get_weights() for d in self.dmps], axis=0)
        if not per_demo:
            for dmp in self.dmps:
                dmp.set_weights(self.mean_weights)
        self.fit_s = time.perf_counter() - t0
        self.per_demo = per_demo

    def run(self, start_q, goal_q, times, demo=0):
        from movement_primitives.dmp._cartesian_dmp import dmp_open_loop_quaternion

        dmp = self.dmps[demo if self.per_demo else 0]
        _, q = dmp_open_loop_quaternion(
            DURATION, 0.0, dmp.dt_, _wxyz(start_q), _wxyz(goal_q), dmp.alpha_y[3:],
            dmp.beta_y[3:], dmp.forcing_term_rot, run_t=float(times[-1] - times[0]),
            int_dt=dmp.int_dt)
        q = _xyzw(q)
        if len(q) != len(times):                  # CartesianDMP's grid: one step more or less
            q = q[:len(times)] if len(q) > len(times) else np.vstack(
                [q, np.repeat(q[-1:], len(times) - len(q), 0)])
        return q


def evaluate(name, make, families, seeds, grids):
    """One candidate on every family; ``grids[k]`` is family k's PNDMP, whose plans give the
    times (settling tail included) every candidate is run on."""
    rows = dict(repro=[], goal1=[], goal_end=[], new_goal=[], tail=[], unit=[], min_dot=[],
                fit_s=[])
    for seed, demos, grid in zip(seeds, families, grids):
        cand = make(demos)
        own = isinstance(cand, Ours) and cand.kind.startswith("PNDMP")
        rows["fit_s"].append(cand.fit_s)
        goal_mean = mean_quaternion([d[2][-1] for d in demos])
        start_mean = mean_quaternion([d[2][0] for d in demos])
        tasks = [(d[1][0], d[1][-1], d[2][0], d[2][-1], i, d[2]) for i, d in enumerate(demos)]
        tasks += [(demos[0][1][0], demos[0][1][-1], start_mean, g, None, None)
                  for g in new_goals(seed, goal_mean)]
        for p0, p1, q0, g, i, demo_q in tasks:
            if own:                                    # PNDMP.generate itself
                times, o = cand.plan(p0, p1, q0, g)
            else:
                times, _ = grid.plan(p0, p1, q0, g)
                o = (cand.run(q0, g, times, demo=i or 0) if isinstance(cand, Cartesian)
                     else cand.run(q0, g, times))
            end = N_SAMPLES - 1
            rows["tail"].append(np.rad2deg(np.max(quaternion_distance(o[end:], g))))
            rows["unit"].append(np.max(np.abs(np.linalg.norm(o, axis=1) - 1.0)))
            rows["min_dot"].append(np.min(np.sum(o[1:] * o[:-1], axis=1)))
            if demo_q is not None:
                rows["repro"].append(np.mean(np.rad2deg(quaternion_distance(o[:N_SAMPLES],
                                                                            demo_q))))
                rows["goal1"].append(np.rad2deg(quaternion_distance(o[end], g)))
                rows["goal_end"].append(np.rad2deg(quaternion_distance(o[-1], g)))
            else:
                rows["new_goal"].append(np.rad2deg(quaternion_distance(o[-1], g)))
    t = families[0][0][0]
    q0, g = families[0][0][2][0], families[0][0][2][-1]
    ms = best_ms(lambda: cand.run(q0, g, t))
    return dict(name=name, repro=np.mean(rows["repro"]), goal1=np.max(rows["goal1"]),
                goal_end=np.max(rows["goal_end"]), new_goal=np.max(rows["new_goal"]),
                tail=np.max(rows["tail"]),
                unit=np.max(rows["unit"]), min_dot=np.min(rows["min_dot"]), ms=ms,
                fit_s=np.mean(rows["fit_s"]))


def main(argv=None):
    args = build_parser().parse_args(argv)
    seeds = list(range(args.seeds))
    families = [turn_family(s, args.demos, args.noise) for s in seeds]
    candidates = [
        ("PNDMP", lambda d: Ours(d, "PNDMP")),
        ("PNDMP euler", lambda d: Ours(d, "PNDMP euler")),
        ("OrientationGMR, interp edges", lambda d: Ours(d, "interp edges")),
        ("OrientationGMR K=5", lambda d: Ours(d, "gmr", 5)),
        ("OrientationGMR K=15", lambda d: Ours(d, "gmr", 15)),
        ("ours + RBF ridge", lambda d: Ours(d, "ours + RBF ridge")),
        ("CartesianDMP", lambda d: Cartesian(d)),
        ("CartesianDMP K=100", lambda d: Cartesian(d, 20.0, 5.0)),
        ("CartesianDMP per demo", lambda d: Cartesian(d, per_demo=True)),
    ]
    grids = [Ours(demos, "PNDMP") for demos in families]
    results = [evaluate(name, make, families, seeds, grids) for name, make in candidates]
    print(f"orientation: {args.seeds} families x {args.demos} demonstrations, 90 +- 3 deg turn "
          f"about a 30 deg tilted axis, {args.noise} deg noise, {N_SAMPLES} samples over "
          f"{DURATION:g} s")
    header = ("method", "repro (deg)", "goal x=1 (deg)", "goal end (deg)",
              "new goal end (deg)", "tail max (deg)", "|q|-1", "min dot", "rollout (ms)",
              "fit (s)")
    print("| " + " | ".join(header) + " |")
    print("| " + " | ".join("---" for _ in header) + " |")
    for r in results:
        print(f"| {r['name']} | {r['repro']:.3f} | {r['goal1']:.3f} | {r['goal_end']:.3f} | "
              f"{r['new_goal']:.3f} | {r['tail']:.3f} | {r['unit']:.1e} | {r['min_dot']:.6f} | "
              f"{r['ms']:.2f} | {r['fit_s']:.2f} |")
    ours = next(r for r in results if r["name"] == "PNDMP")
    ref = next(r for r in results if r["name"] == "CartesianDMP")
    ratio = ours["repro"] / ref["repro"]
    checks = [
        (f"reproduction within 1.2x CartesianDMP's: {ratio:.3f}", ratio <= 1.2),
        (f"goal within 0.5 deg at the plan's end: {max(ours['goal_end'], ours['new_goal']):.3f}",
         max(ours["goal_end"], ours["new_goal"]) < 0.5),
        (f"unit within 1e-9: {ours['unit']:.1e}", ours["unit"] < 1e-9),
        (f"sign-continuous (min dot > 0): {ours['min_dot']:.6f}", ours["min_dot"] > 0),
    ]
    for text, ok in checks:
        print(f"{'PASS' if ok else 'FAIL'}  {text}")
    demos = families[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = PNDMP(10).fit([(t, p) for t, p, _ in demos])
    task = (demos[0][1][0], demos[0][1][-1], DURATION, N_SAMPLES)
    with_q = best_ms(lambda: grids[0].model.generate(*task), 7)
    without = best_ms(lambda: plain.generate(*task), 7)
    n_steps = len(plain.generate(*task).t)
    print(f"PNDMP.generate, {N_SAMPLES} steps + settling ({n_steps} in all): {with_q:.2f} ms "
          f"with orientation, {without:.2f} ms without (best of 7)")
    return 0 if all(ok for _, ok in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
