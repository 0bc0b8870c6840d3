"""Forcing-term statistics on the 2D letters: |f| vs |s f| by phase, derivative noise, GMM target.

Measures, for letters B, E, Q, T, X (first 10 demonstrations, K = 100, D = 20, s_end = 0.01):

1. |f| and |s f| (median, 95th percentile, max) in four phase bins, with the default
   Savitzky-Golay differentiator and with the data's own np.gradient vel/acc.
2. Derivative-noise amplification: white noise of std sigma = 1e-4 of the extent added to the
   positions; std of the change of f and of s f per bin, divided by sigma (gain in units of
   1 / normalised time^2), for savgol and gradient.
3. Tail dominance of a standardised fit: share of the sum of squared standardised targets from
   the second half of the movement (x >= 0.5), for target f and target s f.
4. The decisive test: GMM on standardised [s, target] (scikit-learn GaussianMixture, full, 6
   components, seed 0, pooled 10 demos), GMR mean (package ``gmr``) at the grid phases,
   applied forcing = s * E[f|s] or E[s f|s], FOH rollout to each demo's own start/goal:
   RMSE to the demo / extent, mean over demos.

Run: .venv/bin/python bench/dmp_forcing_stats.py
"""
import argparse
import os

import numpy as np
from gmr import GMM
from sklearn.mixture import GaussianMixture

from pndmp_core.dmp import DMPSettings, extract_forcing, rollout

LETTERS = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "2Dletters")
BINS = [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0001)]
DT = 0.01


def load(letter, n=10):
    d = np.load(os.path.join(LETTERS, f"{letter}.npz"))
    return [(d["pos"][i].T, d["vel"][i].T, d["acc"][i].T) for i in range(n)]


def forcing(demos, settings, supplied):
    out = []
    for pos, vel, acc in demos:
        t = np.arange(pos.shape[0]) * DT
        kw = dict(velocities=vel, accelerations=acc) if supplied else {}
        out.append(extract_forcing(t, pos, settings, **kw))
    return out


def by_bin(x, v):
    rows = []
    for lo, hi in BINS:
        m = (x >= lo) & (x < hi)
        a = np.abs(v[m]).ravel()
        rows.append((np.median(a), np.percentile(a, 95), a.max()))
    return rows


def gmr_rmse(fss, demos, target, settings, n_components=6):
    s = np.concatenate([f.phase for f in fss])
    y = np.concatenate([f.force if target == "f" else f.applied for f in fss])
    data = np.column_stack([s, y])
    mu, sd = data.mean(0), data.std(0)
    z = (data - mu) / sd
    gm = GaussianMixture(n_components, covariance_type="full", random_state=0,
                         reg_covar=1e-6).fit(z)
    model = GMM(n_components, priors=gm.weights_, means=gm.means_, covariances=gm.covariances_)
    errs = []
    for f, (pos, _, _) in zip(fss, demos):
        pred = model.predict([0], ((f.phase - mu[0]) / sd[0])[:, None]) * sd[1:] + mu[1:]
        applied = f.phase[:, None] * pred if target == "f" else pred
        t = np.arange(pos.shape[0]) * DT
        r = rollout(f.start, f.goal, t, applied, settings)
        errs.append(np.sqrt(np.mean((r.position - pos) ** 2)) / np.ptp(pos, axis=0).max())
    return float(np.mean(errs))


def build_parser():
    """The command line of this script: no options (``--help`` prints the docstring's first
    line)."""
    return argparse.ArgumentParser(description=__doc__.splitlines()[0])


def main(argv=None):
    build_parser().parse_args(argv)
    rng = np.random.default_rng(0)
    settings = DMPSettings()
    grad = DMPSettings(differentiator="gradient")
    for letter in "BEQTX":
        demos = load(letter)
        print(f"=== letter {letter} ===")
        for label, st, supplied in (("savgol", settings, False), ("gradient", grad, True)):
            fss = forcing(demos, st, supplied)
            x = np.concatenate([f.x for f in fss])
            for name, attr in (("|f|", "force"), ("|s f|", "applied")):
                v = np.concatenate([getattr(f, attr) for f in fss])
                cells = "  ".join(f"{a:8.3g}/{b:8.3g}/{c:8.3g}" for a, b, c in by_bin(x, v))
                print(f"{label:<9}{name:<6} median/p95/max by x-bin [0,.25,.5,.75,1]: {cells}")
        # 2. noise amplification (demo 0)
        pos = demos[0][0]
        t = np.arange(pos.shape[0]) * DT
        sigma = 1e-4 * np.ptp(pos, axis=0).max()
        noisy = pos + sigma * rng.normal(size=pos.shape)
        for label, st in (("savgol", settings), ("gradient", grad)):
            a, b = extract_forcing(t, pos, st), extract_forcing(t, noisy, st)
            for name, attr in (("f", "force"), ("s f", "applied")):
                d = getattr(b, attr) - getattr(a, attr)
                gains = [np.std(d[(a.x >= lo) & (a.x < hi)]) / sigma for lo, hi in BINS]
                print(f"noise gain {label:<9}{name:<4}" + "".join(f"{g:10.3g}" for g in gains))
        # 3. tail share of standardised targets
        fss = forcing(demos, settings, False)
        x = np.concatenate([f.x for f in fss])
        for name, attr in (("f", "force"), ("s f", "applied")):
            v = np.concatenate([getattr(f, attr) for f in fss])
            zz = ((v - v.mean(0)) / v.std(0)) ** 2
            share = zz[x >= 0.5].sum() / zz.sum()
            print(f"share of standardised {name:<4} sum of squares from x >= 0.5: {share:.3f}")
        # 4. GMR reproduction with either target
        for label, st, supplied in (("savgol", settings, False), ("gradient", grad, True)):
            fss = forcing(demos, st, supplied)
            r_f = gmr_rmse(fss, demos, "f", settings)
            r_sf = gmr_rmse(fss, demos, "sf", settings)
            print(f"GMR(6) rollout RMSE / extent, {label:<9}: target f {r_f:.4f}, "
                  f"target s f {r_sf:.4f}")


if __name__ == "__main__":
    main()
