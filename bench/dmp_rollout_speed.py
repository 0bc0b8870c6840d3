"""Speed and exactness of ways to run the FOH recurrence (200 steps, 3-D), and full rollouts.

Candidates for z_{k+1} = Phi z_k + P a_k + Q a_{k+1} on a (2, n_dims) state:
- loop: a Python loop over steps (pndmp_core.dmp._integrators.propagate_loop), the reference;
- lfilter: two scipy.signal.lfilter ARMA(2,2) calls (the implementation, ``propagate``);
- toeplitz: precomputed impulse-response matrix (2 n_steps, n_steps) times the inputs, with
  the free response from precomputed matrix powers (cached per (K, D, h, n_steps)).

Run: .venv/bin/python bench/dmp_rollout_speed.py
"""
import argparse
import timeit

import numpy as np

from pndmp_core.dmp import DMPSettings, discretise, rollout, time_grid
from pndmp_core.dmp._integrators import propagate, propagate_loop


def toeplitz_factory(phi, p, q, n):
    """Precompute powers and the impulse-response matrices; return a propagate-like function."""
    powers = np.empty((n, 2, 2))
    powers[0] = np.eye(2)
    for k in range(1, n):
        powers[k] = phi @ powers[k - 1]
    g = powers @ p                      # (n, 2): Phi^m P
    hq = powers @ q                     # (n, 2): Phi^m Q
    k_idx, j_idx = np.indices((n, n))
    lag = k_idx - j_idx
    big = np.zeros((n, n, 2))
    m1 = (lag >= 1)
    big[m1] += g[(lag - 1)[m1]]
    m2 = (lag >= 0) & (j_idx >= 1)
    big[m2] += hq[lag[m2]]
    big = big.transpose(0, 2, 1).reshape(2 * n, n)

    def run(z0, a):
        free = np.einsum("kij,jd->kid", powers, z0)
        return free + (big @ a).reshape(n, 2, -1)
    return run


def build_parser():
    """The command line of this script: no options (``--help`` prints the docstring's first
    line)."""
    return argparse.ArgumentParser(description=__doc__.splitlines()[0])


def main(argv=None):
    build_parser().parse_args(argv)
    settings = DMPSettings()
    K, D = settings.stiffness, settings.effective_damping
    n, n_dims = 200, 3
    rng = np.random.default_rng(0)
    a = 300.0 * rng.normal(size=(n, n_dims))
    z0 = rng.normal(size=(2, n_dims))
    phi, p, q = discretise("foh", K, D, 1.0 / (n - 1))
    ref = propagate_loop(phi, p, q, z0, a)
    toe = toeplitz_factory(phi, p, q, n)
    cands = {
        "loop": lambda: propagate_loop(phi, p, q, z0, a),
        "lfilter": lambda: propagate(phi, p, q, z0, a),
        "toeplitz": lambda: toe(z0, a),
    }
    print(f"{'recurrence':<12}{'time [us]':>12}{'max |err| / max |z|':>24}")
    for name, fun in cands.items():
        number = 200 if name == "loop" else 2000
        t = min(timeit.repeat(fun, number=number, repeat=5)) / number
        err = np.abs(fun() - ref).max() / np.abs(ref).max()
        print(f"{name:<12}{t * 1e6:>12.1f}{err:>24.2e}")
    times = time_grid(2.0, n_points=n)
    start, goal = np.zeros(n_dims), np.ones(n_dims)
    print()
    print(f"{'rollout (200 steps, 3-D)':<28}{'time [us]':>12}")
    for method in ("foh", "euler", "zoh"):
        fun = lambda: rollout(start, goal, times, a, settings, method=method)  # noqa: E731
        t = min(timeit.repeat(fun, number=2000, repeat=5)) / 2000
        print(f"{method:<28}{t * 1e6:>12.1f}")
    short = time_grid(2.0, dt=0.0101)
    fun = lambda: rollout(start, goal, short, a[:short.shape[0]], settings)  # noqa: E731
    t = min(timeit.repeat(fun, number=2000, repeat=5)) / 2000
    print(f"{'foh, %d steps, short last' % short.shape[0]:<28}{t * 1e6:>12.1f}")


if __name__ == "__main__":
    main()
