"""The phase-lock M-step prototype (issue 17): the target loop's timing with it.

    python bench/lock_phase.py --lock phase -- timing --cases ...

The prototype patches this process's pndmp_core signed M-step (a private module, which is why
it is a script here and not part of ``pndmp_experiments``): each component's phase coordinate
stays at the positives' mean (its timing), with ``phase+weights`` its weight at the positives'
mass too, and the gradient fallback never moves the phase. Then it runs
``pndmp_experiments.research.dagger_target`` with the arguments after ``--``.
"""
import argparse
import sys

import numpy as np


def lock_phase(weights_too=False):
    """Patch the signed M-step and its gradient fallback (this process only)."""
    from pndmp_core.mixture import _mstep, _pnem

    estimate, gradient = _mstep.estimate_signed_parameters, _mstep.gradient_mean_step

    def locked(U, resp_u, V, resp_v, negative_weight, **kw):
        (w, m, c), info = estimate(U, resp_u, V, resp_v, negative_weight, **kw)
        if negative_weight > 0 and V is not None and V.shape[0] and resp_v is not None:
            pos_mass, ubar, s_pos = _mstep.weighted_moments(U, resp_u)
            m = m.copy()
            m[:, 0] = ubar[:, 0]
            if kw.get("negative_covariance") == "positive_scatter":
                off = m - ubar
                c = _mstep.floor_eigenvalues(s_pos + off[:, :, None] * off[:, None, :],
                                             kw.get("reg", 1e-6))
            if weights_too:
                w = pos_mass / pos_mass.sum()
        return (w, m, c), info

    def fallback(U, resp_u, V, resp_v, negative_weight, means, **kw):
        out = gradient(U, resp_u, V, resp_v, negative_weight, means, **kw)
        out = np.array(out, copy=True)
        out[:, 0] = np.asarray(means)[:, 0]
        return out

    _pnem.estimate_signed_parameters = locked
    _pnem.gradient_mean_step = fallback


def build_parser():
    """The command line: ``--lock`` then the research script's arguments after ``--``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lock", default="phase", choices=["phase", "phase+weights"])
    parser.add_argument("rest", nargs=argparse.REMAINDER,
                        help="arguments of pndmp_experiments.research.dagger_target")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    lock_phase(weights_too=args.lock == "phase+weights")
    from pndmp_experiments.research import dagger_target

    rest = [a for a in args.rest if a != "--"]
    return dagger_target.main(rest + ["--lock", args.lock])


if __name__ == "__main__":
    sys.exit(main())
