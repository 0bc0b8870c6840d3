"""Reproduction of letters with their own extracted forcing: FOH vs Euler vs ZOH at M = 200.

For letters B, E, Q, T, X (first 10 demos, K = 100, D = 20, s_end = 0.01, dt = 0.01 s), the
applied forcing of each demo is extracted (Savitzky-Golay 11/4, or the data's own np.gradient
vel/acc) and rolled out with each integrator on the demo's own grid, start and goal, either at
rest (the DMP convention) or with the demo's estimated initial velocity. Printed: RMSE to the
demo as a percentage of its extent (largest per-dimension range), mean and max over demos, and
letter B demo 0 alone. Then the goal error |y(1) - g| / extent for new goals (shifted by up to
half the extent), without and with ``settle=True``.

Run: .venv/bin/python bench/dmp_reproduction.py
"""
import argparse
import os

import numpy as np

from pndmp_core.dmp import DMPSettings, differentiate, extract_forcing, rollout

LETTERS = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "2Dletters")
DT = 0.01


def build_parser():
    """The command line of this script: no options (``--help`` prints the docstring's first
    line)."""
    return argparse.ArgumentParser(description=__doc__.splitlines()[0])


def main(argv=None):
    build_parser().parse_args(argv)
    savgol, grad = DMPSettings(), DMPSettings(differentiator="gradient")
    t = np.arange(200) * DT
    methods = ("foh", "euler", "zoh")
    print(f"{'letter':<7}{'deriv':<9}{'start':<7}" + "".join(f"{m:>20}" for m in methods))
    print(f"{'':<23}" + "".join(f"{'mean / max / demo0':>20}" for _ in range(3)))
    for letter in "BEQTX":
        d = np.load(os.path.join(LETTERS, f"{letter}.npz"))
        for label, st in (("savgol", savgol), ("gradient", grad)):
            for start in ("rest", "v0"):
                cells = []
                for method in methods:
                    errs = []
                    for i in range(10):
                        pos, vel, acc = d["pos"][i].T, d["vel"][i].T, d["acc"][i].T
                        kw = dict(velocities=vel, accelerations=acc) if label == "gradient" \
                            else {}
                        fs = extract_forcing(t, pos, st, **kw)
                        v0 = None
                        if start == "v0":
                            v0 = vel[0] if label == "gradient" else \
                                differentiate(fs.x, pos, st)[0][0] / fs.duration
                        r = rollout(fs.start, fs.goal, t, fs.applied, st, method=method,
                                    initial_velocity=v0)
                        errs.append(100 * np.sqrt(np.mean((r.position - pos) ** 2))
                                    / np.ptp(pos, axis=0).max())
                    cells.append(f"{np.mean(errs):6.3f}/{np.max(errs):6.3f}/{errs[0]:6.3f}")
                print(f"{letter:<7}{label:<9}{start:<7}" + "".join(f"{c:>20}" for c in cells))
    rng = np.random.default_rng(0)
    print("\nnew goals (20 per letter, shifted by U(-0.5, 0.5) extent), max |y(1) - g| / extent:")
    for letter in "BEQTX":
        d = np.load(os.path.join(LETTERS, f"{letter}.npz"))
        plain, settled, extra = [], [], []
        for i in range(20):
            pos = d["pos"][i % 10].T
            ext = np.ptp(pos, axis=0).max()
            fs = extract_forcing(t, pos, savgol)
            goal = fs.goal + ext * rng.uniform(-0.5, 0.5, 2)
            r = rollout(fs.start, goal, t, fs.applied, savgol)
            plain.append(np.abs(r.goal_error).max() / ext)
            r = rollout(fs.start, goal, t, fs.applied, savgol, settle=True)
            settled.append(np.abs(r.position[-1] - goal).max() / ext)
            extra.append(r.t.shape[0] - 200)
        print(f"{letter}: at x = 1 {max(plain):.2e}; settle=True {max(settled):.2e} "
              f"(extra steps max {max(extra)})")


if __name__ == "__main__":
    main()
