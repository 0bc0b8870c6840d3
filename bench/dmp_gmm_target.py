"""Which regression target for the GMM: the force f or the applied term s f? (method 1.4)

For letters B, E, Q, T, X (first 10 demos, K = 100, s_end = 0.01, savgol 11/4), a GMM is fitted
on standardised [s, target] (scikit-learn GaussianMixture, full covariances, reg_covar 1e-6,
seeds 0..2) and GMR (a vectorised one-input GMR written here; diagonal variances) gives
E[target | s] and Var[target | s] at the grid phases. The applied forcing is s E[f|s]
(target f) or E[s f|s] (target s f). Metrics:

- single: one GMM per demonstration on its own 200 samples; FOH rollout of the GMR forcing vs
  the rollout of the demonstration's own exact forcing (same start, goal, at rest): this is the
  regression error alone. RMSE / extent, mean over the 10 demos and 3 seeds (+- std over seeds).
- pooled: one GMM on all 10 demos; rollout of the GMR forcing vs the rollout of the sample
  mean of the applied forcing over demos (the best any function of s alone can do), each demo's
  start/goal. RMSE / extent, mean over demos, mean +- std over seeds.
- "s f | x": for reference, the bounded target with normalised time x as the GMM input
  instead of the phase (not the method's joint variable; the phase compresses the second half
  of the movement into s in [0.01, 0.1]).
- std ratio: the GMR conditional std of f (target f: sqrt Cov[f|s]; target s f:
  sqrt(Cov[s f|s]) / s) divided by the across-demo std of f at the same step, median per
  half of the movement (1 = calibrated).

Run: .venv/bin/python bench/dmp_gmm_target.py
"""
import argparse
import os
import warnings

import numpy as np
from scipy.special import logsumexp
from sklearn.mixture import GaussianMixture

from pndmp_core.dmp import DMPSettings, extract_forcing, rollout

LETTERS = os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "2Dletters")
DT = 0.01
SEEDS = range(3)


def fit_gmr(s, y, n_components, seed):
    data = np.column_stack([s, y])
    mu, sd = data.mean(0), data.std(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gm = GaussianMixture(n_components, covariance_type="full", random_state=seed,
                             reg_covar=1e-6).fit((data - mu) / sd)
    w, m, c = gm.weights_, gm.means_, gm.covariances_

    def predict(sq):
        """GMR with the scalar input (index 0), vectorised over queries and components."""
        zq = (sq - mu[0]) / sd[0]
        var_i = c[:, 0, 0]                                            # (K,)
        log_h = (np.log(w) - 0.5 * np.log(2 * np.pi * var_i)
                 - 0.5 * (zq[:, None] - m[:, 0]) ** 2 / var_i)        # (n, K)
        h = np.exp(log_h - logsumexp(log_h, axis=1, keepdims=True))
        gain = c[:, 1:, 0] / var_i[:, None]                           # (K, n_out)
        mk = m[None, :, 1:] + gain[None] * (zq[:, None, None] - m[None, :, 0:1])
        mean = np.einsum("nk,nko->no", h, mk)
        cond = np.diagonal(c[:, 1:, 1:], axis1=1, axis2=2) - gain**2 * var_i[:, None]
        var = np.einsum("nk,nko->no", h, cond[None] + (mk - mean[:, None]) ** 2)
        return mean * sd[1:] + mu[1:], var * sd[1:] ** 2
    return predict


def applied_from(target, s, mean):
    return s[:, None] * mean if target == "f" else mean


def inputs(target, f):
    return f.x if target == "s f | x" else f.phase


def outputs(target, f):
    return f.force if target == "f" else f.applied


def build_parser():
    """The command line of this script: no options (``--help`` prints the docstring's first
    line)."""
    return argparse.ArgumentParser(description=__doc__.splitlines()[0])


def main(argv=None):
    build_parser().parse_args(argv)
    settings = DMPSettings()
    t = np.arange(200) * DT
    print(f"{'letter':<7}{'K':>3}  {'target':<9}{'single %':>16}{'pooled %':>16}"
          f"{'std ratio x<.5':>16}{'x>=.5':>8}")
    for letter in "BEQTX":
        pos_all = np.load(os.path.join(LETTERS, f"{letter}.npz"))["pos"][:10]
        demos = [p.T for p in pos_all]
        fss = [extract_forcing(t, p, settings) for p in demos]
        s = fss[0].phase
        x = fss[0].x
        exts = [np.ptp(p, axis=0).max() for p in demos]
        own = [rollout(f.start, f.goal, t, f.applied, settings).position for f in fss]
        mean_applied = np.mean([f.applied for f in fss], axis=0)
        oracle = [rollout(f.start, f.goal, t, mean_applied, settings).position for f in fss]
        f_std = np.std([f.force for f in fss], axis=0)               # (200, 2)
        for n_components in (3, 6, 10):
            for target in ("f", "s f", "s f | x"):
                q = x if target == "s f | x" else s
                single, pooled, ratio = [], [], []
                for seed in SEEDS:
                    errs = []
                    for f, ref, ext in zip(fss, own, exts):
                        mean, _ = fit_gmr(inputs(target, f), outputs(target, f), n_components,
                                          seed)(q)
                        r = rollout(f.start, f.goal, t, applied_from(target, s, mean), settings)
                        errs.append(np.sqrt(np.mean((r.position - ref) ** 2)) / ext)
                    single.append(np.mean(errs))
                    ys = np.concatenate([outputs(target, f) for f in fss])
                    pred = fit_gmr(np.tile(q, len(fss)), ys, n_components, seed)
                    mean, var = pred(q)
                    errs = []
                    for f, ref, ext in zip(fss, oracle, exts):
                        r = rollout(f.start, f.goal, t, applied_from(target, s, mean), settings)
                        errs.append(np.sqrt(np.mean((r.position - ref) ** 2)) / ext)
                    pooled.append(np.mean(errs))
                    std_f = np.sqrt(var) if target == "f" else np.sqrt(var) / s[:, None]
                    ratio.append(std_f / f_std)
                ratio = np.mean(ratio, axis=0)
                early, late = np.median(ratio[:100]), np.median(ratio[100:])
                print(f"{letter:<7}{n_components:>3}  {target:<9}"
                      f"{100 * np.mean(single):>9.2f} +-{100 * np.std(single):>4.2f}"
                      f"{100 * np.mean(pooled):>9.2f} +-{100 * np.std(pooled):>4.2f}"
                      f"{early:>16.2f}{late:>8.2f}")


if __name__ == "__main__":
    main()
